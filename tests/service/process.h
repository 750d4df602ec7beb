#pragma once
// Starts a built binary (the server, the CLI) as a child process, for the
// tests that need a real process: signals, exit codes, stdout.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace wq::test {

inline std::string binary(const std::string& rel) { return std::string(WAVEQUAD_BINARY_DIR) + "/" + rel; }

class Process {
 public:
  // stdout is read through a pipe; stderr goes to stderr_path (or is kept).
  Process(const std::vector<std::string>& argv, const std::string& stderr_path = "",
          const std::vector<std::string>& env = {}) {
    int out[2];
    if (pipe(out) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], 1);
      close(out[0]);
      close(out[1]);
      if (!stderr_path.empty()) {
        int fd = open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) dup2(fd, 2);
      }
      for (const auto& e : env) putenv(const_cast<char*>(e.c_str()));
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    close(out[1]);
    out_ = fdopen(out[0], "r");
  }
  ~Process() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_) fclose(out_);
  }
  bool started() const { return pid_ > 0; }
  // The next stdout line (without the newline); nullopt at EOF.
  std::optional<std::string> line() {
    if (!out_) return std::nullopt;
    char buf[4096];
    if (!fgets(buf, sizeof buf, out_)) return std::nullopt;
    std::string s(buf);
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
  std::string rest() {
    std::string all;
    while (auto l = line()) all += *l + "\n";
    return all;
  }
  void signal(int sig) { kill(pid_, sig); }
  // The exit code (128 + signal when killed), or nullopt on timeout.
  std::optional<int> wait(std::chrono::seconds timeout) {
    auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      int status = 0;
      pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return std::nullopt;
  }

 private:
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
  bool exited_ = false;
};

}  // namespace wq::test
