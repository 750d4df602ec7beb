// Load benchmark of the service: N concurrent clients submit small meshes
// through the one-shot Remesh call for a fixed time against a real
// wavequad-server process on a loopback port. Prints throughput, p50/p95
// latency and the server's peak RSS.
//
//   bench_service [--clients N] [--seconds S] [--workers W] [--mesh NAME]...
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "core/mesh/draco_codec.h"
#include "core/mesh/io.h"
#include "wavequad/v1/remesher.grpc.pb.h"

namespace v1 = wavequad::v1;
using Clock = std::chrono::steady_clock;

namespace {

long peak_rss_kib(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  size_t i = std::min(v.size() - 1, size_t(p * (v.size() - 1) + 0.5));
  return v[i];
}

}  // namespace

int main(int argc, char** argv) {
  int clients = 8, seconds = 20, workers = 2;
  std::vector<std::string> meshes;
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i];
    if (a == "--clients") clients = std::atoi(argv[i + 1]);
    else if (a == "--seconds") seconds = std::atoi(argv[i + 1]);
    else if (a == "--workers") workers = std::atoi(argv[i + 1]);
    else if (a == "--mesh") meshes.push_back(argv[i + 1]);
    else {
      std::cerr << "unknown option " << a << "\n";
      return 64;
    }
  }
  if (meshes.empty()) meshes = {"torus.obj", "hemisphere.off"};
  std::vector<std::string> drafts;
  for (auto& m : meshes) drafts.push_back(wq::encode_draco(wq::read_mesh(std::string(WAVEQUAD_SHARED_MESHES) + "/" + m)));

  // The server as its own process, so its peak RSS is its own.
  int out[2];
  if (pipe(out) != 0) return 70;
  std::string server = std::string(WAVEQUAD_BINARY_DIR) + "/server/wavequad-server";
  std::string w = std::to_string(workers), depth = std::to_string(std::max(64, clients * 2));
  pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], 1);
    close(out[0]);
    int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, 2);
    execl(server.c_str(), server.c_str(), "--listen", "127.0.0.1:0", "--workers", w.c_str(), "--queue-depth",
          depth.c_str(), "--log-level", "warn", (char*)nullptr);
    _exit(127);
  }
  close(out[1]);
  FILE* so = fdopen(out[0], "r");
  char line[256];
  int port = 0;
  while (fgets(line, sizeof line, so))
    if (std::strncmp(line, "listening on port ", 18) == 0) {
      port = std::atoi(line + 18);
      break;
    }
  if (!port) {
    std::cerr << "the server did not start (" << server << ")\n";
    return 69;
  }
  long rss_idle = peak_rss_kib(pid);
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  auto stub = v1::Remesher::NewStub(channel);

  std::mutex mu;
  std::vector<double> latencies;
  std::atomic<int> failed{0};
  std::string first_error;
  const auto end = Clock::now() + std::chrono::seconds(seconds);
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c)
    threads.emplace_back([&, c] {
      for (int k = 0; Clock::now() < end; ++k) {
        v1::RemeshRequest req;
        req.set_mesh_draco(drafts[(c + k) % drafts.size()]);
        grpc::ClientContext ctx;
        auto t0 = Clock::now();
        auto reader = stub->Remesh(&ctx, req);
        v1::RemeshResponse resp;
        bool got = false;
        while (reader->Read(&resp)) got |= resp.has_result();
        auto st = reader->Finish();
        double s = std::chrono::duration<double>(Clock::now() - t0).count();
        std::lock_guard<std::mutex> g(mu);
        if (st.ok() && got) {
          latencies.push_back(s);
        } else {
          ++failed;
          if (first_error.empty()) first_error = st.error_message();
        }
      }
    });
  auto t_start = Clock::now();
  for (auto& t : threads) t.join();
  double wall = std::chrono::duration<double>(Clock::now() - t_start).count();
  long rss_peak = peak_rss_kib(pid);
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);

  std::printf("service load: %d clients, %d workers, %d s, meshes:", clients, workers, seconds);
  for (auto& m : meshes) std::printf(" %s", m.c_str());
  std::printf("\n  jobs succeeded   %zu (failed %d%s%s)\n", latencies.size(), failed.load(),
              first_error.empty() ? "" : ", first error: ", first_error.c_str());
  std::printf("  throughput       %.2f jobs/s (%.1f jobs/min)\n", latencies.size() / wall, 60 * latencies.size() / wall);
  std::printf("  latency p50      %.3f s\n", percentile(latencies, 0.50));
  std::printf("  latency p95      %.3f s\n", percentile(latencies, 0.95));
  std::printf("  server peak RSS  %.1f MiB (idle %.1f MiB)\n", rss_peak / 1024.0, rss_idle / 1024.0);
  std::printf("  server exit      %d\n", WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  return 0;
}
