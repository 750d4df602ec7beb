#pragma once
// Draco <-> PolygonSoup. Draco meshes hold triangles only, so each polygon
// travels as a triangle fan from its first corner and the metadata says how
// to rebuild the polygons.
//  - Exact (default): sequential connectivity, positions stored as doubles
//    without quantization: bit-exact, vertex and face order kept.
//  - Compact: edgebreaker with quantized positions; a per-vertex id attribute
//    and a per-triangle record in the metadata restore the input's vertex
//    order, face order and polygons. Unreferenced vertices are not kept.
#include <string>
#include <string_view>

#include "core/mesh/soup.h"

namespace wq {

struct DracoOptions {
  enum Mode { Exact, Compact } mode = Exact;
  int quantization_bits = 14;  // compact mode only; 1..30
  int compression_level = 7;   // compact mode: 0 (fast) .. 10 (small)
};

std::string encode_draco(const PolygonSoup& soup, const DracoOptions& opt = {});
// Throws InvalidInput for anything that is not a Draco triangle mesh
// (a point cloud, garbage, a truncated buffer).
PolygonSoup decode_draco(std::string_view bytes);

}  // namespace wq
