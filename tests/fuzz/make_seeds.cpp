// Writes fuzz seeds that the shared meshes do not provide: Draco files
// (exact and compact) and a binary STL, made from the given meshes.
#include <cstring>
#include <fstream>
#include <iostream>

#include "core/mesh/io.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: make_seeds OUT_DIR MESH...\n";
    return 64;
  }
  const std::string out = argv[1];
  for (int i = 2; i < argc; ++i) {
    try {
      const wq::PolygonSoup s = wq::read_mesh(argv[i]);
      std::string base = argv[i];
      base = base.substr(base.find_last_of('/') + 1);
      wq::DracoOptions o;
      std::ofstream(out + "/" + base + ".exact.drc", std::ios::binary) << wq::encode_draco(s, o);
      o.mode = wq::DracoOptions::Compact;
      o.quantization_bits = 11;
      std::ofstream(out + "/" + base + ".compact.drc", std::ios::binary) << wq::encode_draco(s, o);
      // Binary STL: 80-byte header, count, 50 bytes per triangle (fans).
      std::string stl(80, ' ');
      uint32_t n = 0;
      std::string body;
      for (const auto& p : s.polygons)
        for (size_t k = 1; k + 1 < p.size(); ++k) {
          float rec[12] = {0, 0, 0};
          const int64_t c[3] = {p[0], p[k], p[k + 1]};
          for (int j = 0; j < 3; ++j)
            for (int d = 0; d < 3; ++d) rec[3 + 3 * j + d] = float(s.points[size_t(c[j])][d]);
          body.append(reinterpret_cast<const char*>(rec), 48);
          body.append(2, '\0');
          ++n;
        }
      stl.append(reinterpret_cast<const char*>(&n), 4);
      std::ofstream(out + "/" + base + ".stl", std::ios::binary) << stl << body;
    } catch (const std::exception& e) {
      std::cerr << argv[i] << ": " << e.what() << "\n";  // a bad seed mesh is skipped
    }
  }
  return 0;
}
