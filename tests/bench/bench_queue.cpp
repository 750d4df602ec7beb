// The Redis queue's throughput and overhead with the real wavequad-server:
// - jobs per minute with 1, 2 and 4 worker processes (one pipeline thread
//   each) behind one API process, for a batch of identical real jobs;
// - the latency the queue adds per job: a job alone end to end through
//   API + Redis + worker, against the same job through one standalone
//   (in-process queue) server, and the dispatch time (CreateJob returned ->
//   a worker started it) on an idle system.
// Usage: bench_queue [--benchmark_filter=...]; WAVEQUAD_BENCH_JOBS (default
// 12) sets the batch size, WAVEQUAD_BENCH_MESH (default torus.obj) the mesh.
#include <benchmark/benchmark.h>
#include <google/protobuf/util/time_util.h>

#include <cstdlib>
#include <filesystem>

#include "../queue/cluster.h"

using namespace wq::testing;
using namespace std::chrono_literals;
using google::protobuf::util::TimeUtil;
using Clock = std::chrono::steady_clock;

namespace {

int batch_size() {
  const char* v = std::getenv("WAVEQUAD_BENCH_JOBS");
  return v ? std::max(1, std::atoi(v)) : 12;
}
std::string mesh_file() {
  const char* v = std::getenv("WAVEQUAD_BENCH_MESH");
  return v ? v : "torus.obj";
}

struct Deployment {
  RedisServerFixture redis;
  std::string logs = make_temp_dir("wq-bench-queue-");
  std::vector<std::unique_ptr<ServerProcess>> servers;
  ServerProcess& add(const std::string& name, std::vector<std::string> args) {
    servers.push_back(std::make_unique<ServerProcess>(logs, name, args));
    return *servers.back();
  }
  ~Deployment() {
    servers.clear();
    std::error_code ec;
    std::filesystem::remove_all(logs, ec);
  }
};

double run_one(wavequad::v1::Remesher::Stub& stub, const std::string& mesh, double* dispatch_s) {
  auto t0 = Clock::now();
  wavequad::v1::Job job;
  if (!create_job(stub, mesh, &job).ok()) throw std::runtime_error("CreateJob failed");
  auto created = Clock::now();
  auto done = wait_job(stub, job.name(), 600s);
  double total = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!done || done->state() != wavequad::v1::JOB_STATE_SUCCEEDED)
    throw std::runtime_error("job did not succeed: " + (done ? done->error().message() : "timeout"));
  if (dispatch_s) {
    // start_time is the worker's wall clock; all processes share this host.
    double start = TimeUtil::TimestampToMilliseconds(done->start_time()) / 1000.0;
    double create = TimeUtil::TimestampToMilliseconds(done->create_time()) / 1000.0;
    *dispatch_s = start - create;
  }
  (void)created;
  return total;
}

void BM_QueueThroughput(benchmark::State& state) {
  const int workers = static_cast<int>(state.range(0));
  const int jobs = batch_size();
  const std::string mesh = shared_mesh_draco(mesh_file());
  for (auto _ : state) {
    Deployment d;
    auto& api = d.add("api", {"--role", "api", "--queue", d.redis.url(), "--queue-depth", "1000"});
    for (int i = 0; i < workers; ++i)
      d.add("worker-" + std::to_string(i), {"--role", "worker", "--queue", d.redis.url(), "--workers", "1"});
    auto stub = api.stub();
    auto t0 = Clock::now();
    std::vector<wavequad::v1::Job> submitted(jobs);
    for (auto& j : submitted)
      if (!create_job(*stub, mesh, &j).ok()) state.SkipWithError("CreateJob failed");
    for (auto& j : submitted) {
      auto done = wait_job(*stub, j.name(), 1800s);
      if (!done || done->state() != wavequad::v1::JOB_STATE_SUCCEEDED) state.SkipWithError("a job failed");
    }
    double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    state.SetIterationTime(seconds);
    state.counters["jobs"] = jobs;
    state.counters["worker_procs"] = workers;
    state.counters["jobs_per_min"] = jobs / seconds * 60.0;
  }
}

void BM_QueueAddedLatency(benchmark::State& state) {
  const std::string mesh = shared_mesh_draco(mesh_file());
  const int rounds = 5;
  for (auto _ : state) {
    double standalone = 0, queued = 0, dispatch = 0;
    {
      Deployment d;
      auto& s = d.add("standalone", {"--workers", "1"});
      auto stub = s.stub();
      run_one(*stub, mesh, nullptr);  // warm-up
      for (int i = 0; i < rounds; ++i) standalone += run_one(*stub, mesh, nullptr);
    }
    {
      Deployment d;
      auto& api = d.add("api", {"--role", "api", "--queue", d.redis.url()});
      d.add("worker", {"--role", "worker", "--queue", d.redis.url(), "--workers", "1"});
      auto stub = api.stub();
      run_one(*stub, mesh, nullptr);
      for (int i = 0; i < rounds; ++i) {
        double disp = 0;
        queued += run_one(*stub, mesh, &disp);
        dispatch += disp;
      }
    }
    state.SetIterationTime(queued / rounds);
    state.counters["standalone_s"] = standalone / rounds;
    state.counters["queued_s"] = queued / rounds;
    state.counters["added_ms"] = (queued - standalone) / rounds * 1000.0;
    state.counters["dispatch_ms"] = dispatch / rounds * 1000.0;
  }
}

}  // namespace

BENCHMARK(BM_QueueThroughput)->Arg(1)->Arg(2)->Arg(4)->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);
BENCHMARK(BM_QueueAddedLatency)->Iterations(1)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
