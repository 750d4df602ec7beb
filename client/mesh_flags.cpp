#include "client/mesh_flags.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>

namespace wq::cli {

void add_mesh_limit_flags(Args& args) {
  args.option("max-file-mb", "1024", "largest input file, MiB");
  args.option("max-vertices", "20000000", "largest input vertex count");
  args.option("max-faces", "40000000", "largest input face count");
}

ReadOptions read_options_from_flags(const Args& args, const std::string& command) {
  ReadOptions r;
  const long long mb = args.integer("max-file-mb"), mv = args.integer("max-vertices"), mf = args.integer("max-faces");
  if (mb <= 0 || mv <= 0 || mf <= 0) throw UsageError(command + ": limits must be positive");
  r.max_file_bytes = uint64_t(mb) << 20;
  r.max_vertices = uint64_t(mv);
  r.max_faces = uint64_t(mf);
  return r;
}

bool input_readable(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (in) return true;
  std::cerr << "wavequad: cannot open input '" << path << "': " << std::strerror(errno) << "\n";
  return false;
}

}  // namespace wq::cli
