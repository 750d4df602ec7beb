// wavequad: one binary, one subcommand per task (see `wavequad --help`).
#include <malloc.h>

#include <iostream>

#include "client/cli.h"

int main(int argc, char** argv) {
  using namespace wq::cli;
  // The solvers allocate and free blocks of tens of MB per factorization and
  // per round; glibc's default returns them to the system and faults them in
  // again. One command is one process, so the heap may keep what it freed:
  // fandisk at 2000 quads, 433K -> 198K page faults, fields 10.0 -> 8.0 s,
  // param 4.4 -> 2.3 s, the same mesh, 33 MB more peak RSS.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  auto usage = [] {
    std::cout << "usage: wavequad COMMAND [options]   (wavequad COMMAND --help for its options)\n\ncommands:\n";
    for (auto& [name, c] : commands()) std::cout << "  " << name << "\n      " << c.summary << "\n";
  };
  if (argc < 2) {
    usage();
    return kUsage;
  }
  std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    usage();
    return kOk;
  }
  auto it = commands().find(name);
  if (it == commands().end()) {
    std::cerr << "wavequad: unknown command '" << name << "' (wavequad --help lists them)\n";
    return kUsage;
  }
  return run_guarded([&] { return it->second.run(argc - 2, argv + 2); });
}
