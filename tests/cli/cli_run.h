#pragma once
// Runs the built `wavequad` binary as a user would, for the CLI tests.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace wq::test {

inline const std::string kBinary = WAVEQUAD_BINARY_DIR "/client/wavequad";
inline const std::string kData = WAVEQUAD_TEST_DATA;

struct CliRun {
  int code = -1;
  std::string out;  // stdout
};

// `wavequad ARGS` with stderr discarded: its exit code and stdout.
inline CliRun run(const std::string& args) {
  CliRun r;
  const std::string cmd = kBinary + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

}  // namespace wq::test
