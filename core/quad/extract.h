#pragma once
// Paper §6 / ALGORITHM.md §8: subdivision of every chart into a grid of
// quads (s x s, or per-edge counts equal on opposite sides), shared sides and
// corners created once (watertight), points on the input surface, output in
// input units.
#include <cstdint>
#include <vector>

#include "core/common/context.h"
#include "core/mesh/surface.h"
#include "core/msc/quasi_dual.h"
#include "core/param/chart_param.h"
#include "core/quad/side_counts.h"
#include "core/quad/smooth.h"

namespace wq {

struct QuadOptions {
  int subdivision = 1;  // s: quads per chart side
  // Quads along each quasi-dual edge and the charts cut at a flat corner
  // (side_counts.h); edge_count empty: s on every edge, every chart a grid.
  SideCounts counts;
  SideCountOptions count_options;  // for the caller that computes counts
  // Refuse (LimitExceeded) to build more quads than this.
  uint64_t max_quads = 50'000'000;
  QuadSmoothOptions smoothing;
};

struct QuadResult {
  QuadMesh mesh;  // input units
  // Per output vertex: the mesh face it lies on, for the report's distances.
  std::vector<int> vertex_face;
  std::vector<int> quad_chart;  // per quad
  QuadSmoothStats smoothing;
};

// Throws NumericalFailure with the reason when the result would not be an
// edge- and vertex-manifold, consistently oriented quad mesh with the input's
// Euler characteristic.
QuadResult extract_quads(const Surface& surface, const FieldResult& fields,
                         const ChartParameterization& param, const QuadOptions& options,
                         StageContext& ctx);

}  // namespace wq
