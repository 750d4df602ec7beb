#pragma once
// A real redis-server for a test: its own loopback port and temp directory,
// AOF on with fsync per write, stopped (and its directory removed) with the
// fixture. restart() keeps the port and the data so tests can check that
// nothing queued is lost.
#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>

#include "process.h"
#include "server/redis_client.h"

namespace wq::testing {
using namespace wq::server;

class RedisServerFixture {
 public:
  RedisServerFixture() : dir_(make_temp_dir("wq-redis-")) {
    for (int attempt = 0; attempt < 5; ++attempt) {
      port_ = free_loopback_port();
      if (start_once()) return;
    }
    throw std::runtime_error("redis-server did not start; log:\n" + proc_.log());
  }
  ~RedisServerFixture() {
    stop();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  int port() const { return port_; }
  const std::string& dir() const { return dir_; }
  RedisEndpoint endpoint() const { return RedisEndpoint{"127.0.0.1", port_, 0}; }
  std::string url() const { return "redis://127.0.0.1:" + std::to_string(port_); }
  pid_t pid() const { return proc_.pid(); }

  // Clean shutdown: redis-server flushes the AOF on SIGTERM.
  void stop() {
    if (!proc_.running()) return;
    proc_.signal(SIGTERM);
    if (proc_.wait(std::chrono::seconds(10)) == -1) proc_.kill_and_wait();
  }
  // A crash: no chance to flush anything not already fsynced.
  void kill9() { proc_.kill_and_wait(); }
  void start() {
    for (int attempt = 0; attempt < 50; ++attempt) {
      if (start_once()) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));  // port in TIME_WAIT
    }
    throw std::runtime_error("redis-server did not restart; log:\n" + proc_.log());
  }
  void restart() {
    stop();
    start();
  }

 private:
  bool start_once() {
    proc_ = ChildProcess("/usr/bin/redis-server",
                         {"--port", std::to_string(port_), "--bind", "127.0.0.1",
                          "--dir", dir_, "--appendonly", "yes", "--appendfsync", "always",
                          "--save", "", "--daemonize", "no", "--protected-mode", "yes",
                          "--enable-debug-command", "local",
                          "--logfile", ""},
                         dir_ + "/redis.log");
    auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    RedisClient c(endpoint(), RedisClientOptions{std::chrono::milliseconds(200),
                                                 std::chrono::milliseconds(1000)});
    while (std::chrono::steady_clock::now() < until) {
      if (!proc_.running()) return false;
      try {
        auto r = c.command_unchecked({"PING"});
        // LOADING while the AOF is replayed: keep waiting.
        if (!r.is_error()) return true;
      } catch (const RedisUnavailable&) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    proc_.kill_and_wait();
    return false;
  }

  std::string dir_;
  int port_ = 0;
  ChildProcess proc_;
};

}  // namespace wq::testing
