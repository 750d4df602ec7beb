// deploy/ checked against the build (no Docker engine here): the image's
// package lists against install-deps.sh and the binaries' linked libraries,
// the compose file and Kubernetes manifests against the server's flags, and
// deploy/redis.conf against the real redis-server.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "queue/process.h"
#include "server/redis_client.h"
#include "server/redis_job_store.h"

using namespace std::chrono_literals;

namespace {

const std::string kRepo = std::filesystem::path(WAVEQUAD_TEST_DATA).parent_path().parent_path().string();
const std::string kServer = std::string(WAVEQUAD_BINARY_DIR) + "/server/wavequad-server";
const std::string kClient = std::string(WAVEQUAD_BINARY_DIR) + "/client/wavequad";

std::string run(const std::string& cmd, int* status) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  *status = pclose(p);
  return out;
}

}  // namespace

TEST(Deploy, ImageManifestsAndComposeAgreeWithTheBuild) {
  for (const auto& b : {kServer, kClient})
    if (!std::filesystem::exists(b)) GTEST_SKIP() << "build " << b << " first";
  wq::server::RedisQueueOptions defaults;
  int status = 0;
  std::string out = run("/usr/bin/python3 " + kRepo + "/tests/queue/check_deploy.py --repo " + kRepo + " --server " +
                            kServer + " --client " + kClient + " --stream " + defaults.key_prefix +
                            ":queue --group " + defaults.group,
                        &status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("deploy: 0 problem(s)"), std::string::npos) << out;
}

TEST(Deploy, RedisServerAcceptsTheShippedConfigWithAofOn) {
  std::string dir = wq::testing::make_temp_dir("wq-redisconf-");
  // The shipped file names the container's volume (`dir /data`), which Redis
  // must be able to enter while it reads the file; point that one line at a
  // temp dir and keep every other line as shipped.
  std::ifstream shipped(kRepo + "/deploy/redis.conf");
  ASSERT_TRUE(shipped) << "deploy/redis.conf";
  std::ofstream conf(dir + "/redis.conf");
  int dir_lines = 0;
  for (std::string line; std::getline(shipped, line);) {
    if (line.rfind("dir ", 0) == 0) {
      line = "dir " + dir;
      ++dir_lines;
    }
    conf << line << "\n";
  }
  conf.close();
  ASSERT_EQ(dir_lines, 1) << "deploy/redis.conf should set dir exactly once";
  int port = wq::testing::free_loopback_port();
  wq::testing::ChildProcess redis("/usr/bin/redis-server",
                                  {dir + "/redis.conf", "--port", std::to_string(port), "--bind", "127.0.0.1",
                                   "--daemonize", "no"},
                                  dir + "/log");
  wq::server::RedisClient c(wq::server::RedisEndpoint{"127.0.0.1", port, 0},
                            wq::server::RedisClientOptions{200ms, 1000ms});
  bool up = false;
  for (int i = 0; i < 200 && !up; ++i) {
    try {
      up = c.command({"PING"}).value().str() == "PONG";
    } catch (const std::exception&) {
      std::this_thread::sleep_for(20ms);
    }
  }
  ASSERT_TRUE(up) << redis.log();
  auto aof = c.command({"CONFIG", "GET", "appendonly"});
  EXPECT_EQ(aof.value()[1].string(), "yes");
  auto fsync = c.command({"CONFIG", "GET", "appendfsync"});
  EXPECT_EQ(fsync.value()[1].string(), "always");
  auto policy = c.command({"CONFIG", "GET", "maxmemory-policy"});
  EXPECT_EQ(policy.value()[1].string(), "noeviction");
  redis.signal(SIGTERM);
  redis.wait(10s);
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}
