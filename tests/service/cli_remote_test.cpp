// The CLI's remote commands against a real server: submit/watch/get/cancel/
// jobs, $WAVEQUAD_SERVER, and the exit codes 69 unavailable, 75 busy, 65
// refused input.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "process.h"
#include "service_fixture.h"

namespace wq::test {
namespace {

namespace fs = std::filesystem;

std::string cli() { return binary("client/wavequad"); }

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct CliRun {
  int code = -1;
  std::string out, err;
};

CliRun run_cli(std::vector<std::string> argv, const std::vector<std::string>& env = {}) {
  static int n = 0;
  std::string err_path = ::testing::TempDir() + "/wavequad-cli-" + std::to_string(::getpid()) + "-" +
                         std::to_string(n++) + ".err";
  argv.insert(argv.begin(), cli());
  Process p(argv, err_path, env);
  CliRun r;
  r.out = p.rest();
  r.code = p.wait(std::chrono::seconds(600)).value_or(-1);
  r.err = slurp(err_path);
  return r;
}

class CliRemote : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("wavequad-cli-remote-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(CliRemote, UnavailableServerExits69) {
  // Port 1 on loopback: nothing listens there.
  CliRun r = run_cli({"submit", shared_mesh("torus.obj"), "-o", path("out.obj"), "--server", "127.0.0.1:1",
               "--call-timeout", "5"});
  EXPECT_EQ(r.code, 69) << r.err;
  r = run_cli({"jobs", "--server", "127.0.0.1:1", "--call-timeout", "5"});
  EXPECT_EQ(r.code, 69) << r.err;
}

TEST_F(CliRemote, BusyServerExits75AndRefusedInputExits65) {
  auto o = loopback_options();
  o.workers = 0;
  o.queue_depth = 1;
  TestServer s(o);
  // Refused input first: a full queue answers before validation.
  CliRun refused = run_cli({"submit", shared_mesh("beetle.obj"), "--detach", "--server", s.address()});
  EXPECT_EQ(refused.code, 65) << refused.err;
  EXPECT_NE(refused.err.find("manifold"), std::string::npos) << refused.err;
  CliRun first = run_cli({"submit", shared_mesh("torus.obj"), "--detach", "--server", s.address()});
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_EQ(first.out.rfind("jobs/", 0), 0u) << first.out;
  CliRun busy = run_cli({"submit", shared_mesh("torus.obj"), "--detach", "--server", s.address()});
  EXPECT_EQ(busy.code, 75) << busy.err;
  EXPECT_NE(busy.err.find("queue"), std::string::npos) << busy.err;
}

TEST_F(CliRemote, JobsCancelAndServerFromTheEnvironment) {
  auto o = loopback_options();
  o.workers = 0;
  TestServer s(o);
  const std::vector<std::string> env = {"WAVEQUAD_SERVER=" + s.address()};
  CliRun sub = run_cli({"submit", shared_mesh("torus.obj"), "--detach"}, env);
  ASSERT_EQ(sub.code, 0) << sub.err;
  std::string name = sub.out.substr(0, sub.out.find('\n'));
  CliRun jobs = run_cli({"jobs"}, env);
  ASSERT_EQ(jobs.code, 0) << jobs.err;
  EXPECT_NE(jobs.out.find(name), std::string::npos) << jobs.out;
  EXPECT_NE(jobs.out.find("QUEUED"), std::string::npos) << jobs.out;
  CliRun cancel = run_cli({"cancel", name.substr(5)}, env);  // a bare id works too
  EXPECT_EQ(cancel.code, 0) << cancel.err;
  EXPECT_NE(cancel.out.find("CANCELLED"), std::string::npos) << cancel.out;
  CliRun again = run_cli({"cancel", name}, env);
  EXPECT_EQ(again.code, 65) << again.err;
  CliRun watch = run_cli({"watch", name}, env);
  EXPECT_EQ(watch.code, 75) << watch.err;
  EXPECT_NE(watch.err.find("CANCELLED"), std::string::npos) << watch.err;
  CliRun get = run_cli({"get", name, "-o", path("x.obj")}, env);
  EXPECT_EQ(get.code, 65) << get.err;
  CliRun missing = run_cli({"get", "jobs/nosuchjob", "-o", path("x.obj")}, env);
  EXPECT_EQ(missing.code, 66) << missing.err;
  CliRun cancelled_only = run_cli({"jobs", "--state", "cancelled"}, env);
  EXPECT_NE(cancelled_only.out.find(name), std::string::npos) << cancelled_only.out;
}

TEST_F(CliRemote, SubmitWritesWhatRemeshWritesInProcess) {
  const std::string mesh = shared_mesh("torus.obj");
  CliRun local = run_cli({"remesh", mesh, "-o", path("local.obj"), "--report", path("local.json"), "--quiet"});
  ASSERT_EQ(local.code, 0) << "the in-process remesh of torus.obj failed: " << local.err;

  auto o = loopback_options();
  o.workers = 1;
  TestServer s(o);
  CliRun remote = run_cli({"submit", mesh, "-o", path("remote.obj"), "--report", path("remote.json"), "--server",
                    s.address()});
  ASSERT_EQ(remote.code, 0) << remote.err;
  EXPECT_EQ(slurp(path("remote.obj")), slurp(path("local.obj")));
  // Not a terminal: one line per stage.
  EXPECT_NE(remote.err.find("stage 1/7 prepare"), std::string::npos) << remote.err;
  EXPECT_NE(remote.err.find("SUCCEEDED"), std::string::npos) << remote.err;
  EXPECT_FALSE(slurp(path("remote.json")).empty());

  // Detach, then watch and get: the same mesh again.
  CliRun sub = run_cli({"submit", mesh, "--detach", "--server", s.address()});
  ASSERT_EQ(sub.code, 0) << sub.err;
  std::string name = sub.out.substr(0, sub.out.find('\n'));
  CliRun watch = run_cli({"watch", name, "--server", s.address()});
  EXPECT_EQ(watch.code, 0) << watch.err;
  CliRun get = run_cli({"get", name, "-o", path("again.obj"), "--server", s.address()});
  EXPECT_EQ(get.code, 0) << get.err;
  EXPECT_EQ(slurp(path("again.obj")), slurp(path("local.obj")));
}

}  // namespace
}  // namespace wq::test
