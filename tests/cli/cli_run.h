#pragma once
// Runs the built `wavequad` binary as a user would, for the CLI tests.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

namespace wq::test {

inline const std::string kBinary = WAVEQUAD_BINARY_DIR "/client/wavequad";
inline const std::string kData = WAVEQUAD_TEST_DATA;

struct CliRun {
  int code = -1;
  std::string out;  // stdout
  std::string err;  // stderr, when run() was given a file for it
};

// `wavequad ARGS`: its exit code and stdout; stderr goes to err_path and
// comes back in `err`, or is discarded when err_path is empty.
inline CliRun run(const std::string& args, const std::string& err_path = "") {
  CliRun r;
  const std::string cmd = kBinary + " " + args + " 2>" + (err_path.empty() ? "/dev/null" : err_path);
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  if (!err_path.empty()) {
    std::ifstream f(err_path, std::ios::binary);
    r.err.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  return r;
}

}  // namespace wq::test
