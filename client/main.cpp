// wavequad: one binary, one subcommand per task (see `wavequad --help`).
#include <iostream>

#include "client/cli.h"
#include "core/common/heap.h"

int main(int argc, char** argv) {
  using namespace wq::cli;
  wq::keep_freed_heap_memory();  // one command is one process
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
