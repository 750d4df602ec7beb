#pragma once
// What every fuzz target does after parsing: validate and prepare the
// surface, which must either succeed or throw one of core's errors.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/common/errors.h"
#include "core/mesh/validate.h"

namespace wq::fuzz {

// Small limits keep each run fast; hitting one is a normal outcome.
inline ReadOptions limits() {
  ReadOptions o;
  o.max_file_bytes = 1 << 20;
  o.max_vertices = 200000;
  o.max_faces = 200000;
  return o;
}

inline void check_soup(const PolygonSoup& soup) {
  RepairOptions opt;
  opt.limits = limits();
  (void)validate(soup, opt);
  for (auto policy : {NonManifoldEdgePolicy::Refuse, NonManifoldEdgePolicy::DropFaces}) {
    opt.non_manifold_edges = policy;
    try {
      MeshFindings f;
      Surface s = prepare_surface(soup, opt, &f);
      (void)f.summary();
      if (s.mesh.n_faces() != s.input_face_of.size()) __builtin_trap();
    } catch (const Error&) {
    }
  }
}

template <class Reader>
int run(const uint8_t* data, size_t size, Reader read) {
  std::string_view bytes(reinterpret_cast<const char*>(data), size);
  PolygonSoup soup;
  try {
    soup = read(bytes);
  } catch (const Error&) {
    return 0;  // refused with a message: fine
  }
  check_soup(soup);
  return 0;
}

}  // namespace wq::fuzz
