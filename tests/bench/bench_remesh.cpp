// End-to-end figures of issue "charts and quads": `remesh` in-process at a
// quad-count target, one child process per mesh so each peak RSS is its own.
// Prints wall time, peak RSS, quads, inverted quads (a corner with a scaled
// Jacobian <= 0), interior singularities, the share of
// quad corners within 90 +- 10 degrees and the Hausdorff distances.
//
//   bench_remesh [--quads N] [MESH ...]   (default: fandisk.off igea.ply at 5000)
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/common/errors.h"
#include "core/mesh/io.h"
#include "core/pipeline.h"

namespace {

int run_one(const std::string& file, int quads) {
  const std::string path = file.find('/') == std::string::npos ? std::string(WAVEQUAD_SHARED_MESHES) + "/" + file : file;
  const auto start = std::chrono::steady_clock::now();
  try {
    const wq::PolygonSoup soup = wq::read_mesh(path);
    wavequad::v1::Constraints c;
    c.mutable_targets()->set_quads(quads);
    wq::StageContext ctx;
    const wq::RemeshOutput out = wq::remesh(soup, c, wavequad::v1::RemeshOptions{}, ctx);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const auto& r = out.report;
    uint64_t interior = 0;
    for (const auto& v : r.singularities().interior_valences()) interior += v.count();
    std::printf("%-28s %6d %8.2f %8.1f %7llu %8llu %6llu %7.1f %10.2e %10.2e\n", file.c_str(), quads, seconds,
                double(ru.ru_maxrss) / 1024.0, static_cast<unsigned long long>(r.quads().quads()),
                static_cast<unsigned long long>(r.quads().inverted_quads()),
                static_cast<unsigned long long>(interior), 100.0 * r.quads().share_within_10_of_90(),
                r.distances().input_to_quads_max_relative(), r.distances().quads_to_input_max_relative());
    return 0;
  } catch (const std::exception& e) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%-28s %6d %8.2f failed: %s\n", file.c_str(), quads, seconds, e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  int quads = 5000;
  std::vector<std::string> meshes;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quads" && i + 1 < argc) {
      quads = std::atoi(argv[++i]);
    } else {
      meshes.push_back(a);
    }
  }
  if (meshes.empty()) meshes = {"fandisk.off", "igea.ply"};
  std::printf("%-28s %6s %8s %8s %7s %8s %6s %7s %10s %10s\n", "mesh", "target", "wall_s", "peak_MiB", "quads",
              "inverted", "N_sp", "90+-10%", "in->out/d", "out->in/d");
  std::fflush(stdout);
  int failures = 0;
  for (const auto& m : meshes) {
    const pid_t pid = fork();
    if (pid == 0) {
      const int rc = run_one(m, quads);
      std::fflush(stdout);
      _exit(rc);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failures;
  }
  return failures == 0 ? 0 : 1;
}
