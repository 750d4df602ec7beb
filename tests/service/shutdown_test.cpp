// The wavequad-server binary: --help lists every limit with its default, and
// SIGTERM during jobs drains in order and exits 0 without losing finished
// results to connected clients.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "process.h"
#include "service_fixture.h"

namespace wq::test {
namespace {

std::string server_binary() { return binary("server/wavequad-server"); }

TEST(ServerBinary, HelpListsEveryFlagWithItsDefault) {
  Process p({server_binary(), "--help"});
  ASSERT_TRUE(p.started());
  std::string help = p.rest();
  EXPECT_EQ(p.wait(std::chrono::seconds(10)), 0);
  for (const char* flag : {"--listen ADDR  (default: 0.0.0.0:50051)", "--workers N  (default: 2)",
                           "--queue-depth N  (default: 64)", "--max-request-mb N  (default: 64)",
                           "--max-vertices N  (default: 2000000)", "--job-timeout SEC  (default: 600)",
                           "--result-ttl SEC  (default: 3600)", "--tls-cert", "--tls-key", "--tls-client-ca",
                           "--log-format text|json  (default: text)"})
    EXPECT_NE(help.find(flag), std::string::npos) << flag << "\n" << help;
}

TEST(ServerBinary, BadFlagIsAUsageError) {
  Process p({server_binary(), "--workers", "many"}, "/dev/null");
  EXPECT_EQ(p.wait(std::chrono::seconds(10)), 64);
}

// Starts the binary on a free loopback port and connects.
struct ServerProcess {
  std::unique_ptr<Process> proc;
  std::unique_ptr<v1::Remesher::Stub> stub;
  int port = 0;
  ServerProcess(std::vector<std::string> extra, const std::string& log) {
    std::vector<std::string> argv = {server_binary(), "--listen", "127.0.0.1:0"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    proc = std::make_unique<Process>(argv, log);
    while (auto l = proc->line()) {
      if (l->rfind("listening on port ", 0) == 0) {
        port = std::stoi(l->substr(18));
        break;
      }
    }
    if (port)
      stub = v1::Remesher::NewStub(
          grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  }
};

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ServerBinary, SigtermDrainsRunningJobsKeepsResultsForWatchersAndExitsZero) {
  const std::string log = ::testing::TempDir() + "/wavequad-server-sigterm.log";
  ServerProcess sp({"--workers", "1", "--shutdown-grace", "120", "--log-format", "json"}, log);
  ASSERT_NE(sp.port, 0) << slurp(log);
  v1::Job running, queued;
  auto ctx = context();
  ASSERT_TRUE(sp.stub->CreateJob(ctx.get(), create_request(draco_of("torus.obj")), &running).ok());
  ctx = context();
  ASSERT_TRUE(sp.stub->CreateJob(ctx.get(), create_request(draco_of("torus.obj")), &queued).ok());

  std::vector<v1::JobEvent> events_running, events_queued;
  grpc::Status st_running, st_queued;
  std::thread w1([&] { events_running = watch_all(*sp.stub, running.name(), true, &st_running); });
  std::thread w2([&] { events_queued = watch_all(*sp.stub, queued.name(), false, &st_queued); });
  // SIGTERM once the first job runs.
  for (int i = 0; i < 2000; ++i) {
    v1::GetJobRequest g;
    g.set_name(running.name());
    v1::Job now;
    auto c = context();
    if (sp.stub->GetJob(c.get(), g, &now).ok() && now.state() != v1::JOB_STATE_QUEUED) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  sp.proc->signal(SIGTERM);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  v1::Job refused;
  ctx = context();
  auto st = sp.stub->CreateJob(ctx.get(), create_request(draco_of("torus.obj")), &refused);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE) << st.error_message();

  w1.join();
  w2.join();
  auto code = sp.proc->wait(std::chrono::seconds(150));
  EXPECT_EQ(code, std::optional<int>(0)) << slurp(log);

  ASSERT_TRUE(st_running.ok()) << st_running.error_message();
  ASSERT_FALSE(events_running.empty());
  const auto& end = events_running.back();
  ASSERT_EQ(end.kind(), v1::JobEvent::KIND_FINISHED);
  // The job ran to its end within the grace period (the torus remeshes in
  // a few seconds) and its result reached the watcher.
  EXPECT_NE(end.job().error().code(), int(grpc::StatusCode::UNAVAILABLE)) << end.job().error().message();
  EXPECT_EQ(end.job().state(), v1::JOB_STATE_SUCCEEDED) << end.job().error().message();
  EXPECT_FALSE(end.result().mesh_draco().empty());

  ASSERT_TRUE(st_queued.ok()) << st_queued.error_message();
  ASSERT_FALSE(events_queued.empty());
  EXPECT_EQ(events_queued.back().job().state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(events_queued.back().job().error().code(), int(grpc::StatusCode::UNAVAILABLE));

  // JSON logs: every line an object with the job id field.
  std::istringstream lines(slurp(log));
  std::string line;
  int n = 0, with_job = 0;
  while (std::getline(lines, line)) {
    if (line.empty()) continue;
    ++n;
    EXPECT_EQ(line.front(), '{') << line;
    EXPECT_EQ(line.back(), '}') << line;
    if (line.find("\"job\":\"" + running.name().substr(5) + "\"") != std::string::npos) ++with_job;
  }
  EXPECT_GT(n, 3);
  EXPECT_GE(with_job, 2);
}

TEST(ServerBinary, PastTheGracePeriodRunningJobsAreCancelledAndTheServerExitsZero) {
  const std::string log = ::testing::TempDir() + "/wavequad-server-grace.log";
  ServerProcess sp({"--workers", "1", "--shutdown-grace", "1"}, log);
  ASSERT_NE(sp.port, 0) << slurp(log);
  v1::Job job;
  auto ctx = context();
  ASSERT_TRUE(sp.stub->CreateJob(ctx.get(), create_request(draco_of("fandisk.off")), &job).ok());
  std::vector<v1::JobEvent> events;
  grpc::Status st;
  std::thread w([&] { events = watch_all(*sp.stub, job.name(), false, &st, 120, 0); });
  for (int i = 0; i < 2000; ++i) {  // SIGTERM once the job is in its fields stage
    v1::GetJobRequest g;
    g.set_name(job.name());
    v1::Job now;
    auto c = context();
    if (sp.stub->GetJob(c.get(), g, &now).ok() && (now.stage_index() >= 1 || server::is_terminal(now.state())))
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  auto t0 = std::chrono::steady_clock::now();
  sp.proc->signal(SIGTERM);
  w.join();
  auto code = sp.proc->wait(std::chrono::seconds(60));
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(code, std::optional<int>(0)) << slurp(log);
  EXPECT_LT(seconds, 10.0) << "grace 1 s, cancel within a second, then the shutdown";
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().kind(), v1::JobEvent::KIND_FINISHED);
  EXPECT_EQ(events.back().job().state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(events.back().job().error().code(), int(grpc::StatusCode::UNAVAILABLE))
      << events.back().job().error().message();
}

TEST(ServerBinary, SigintWithNoJobsExitsZero) {
  const std::string log = ::testing::TempDir() + "/wavequad-server-sigint.log";
  ServerProcess sp({"--workers", "1"}, log);
  ASSERT_NE(sp.port, 0) << slurp(log);
  sp.proc->signal(SIGINT);
  EXPECT_EQ(sp.proc->wait(std::chrono::seconds(30)), std::optional<int>(0)) << slurp(log);
}

}  // namespace
}  // namespace wq::test
