#pragma once
// Smoothing of the extracted quads on the input surface. The charts' maps
// meet along quasi-dual edges that are mesh paths and are relaxed only by
// sliding along them (no migration), so grid lines kink where charts meet and
// a chart whose 3D shape is far from its rectangle squeezes quads until a few
// fold. Each vertex moves toward the mean of its quad-edge neighbours (which
// keeps any affine grid, so anisotropic and graded sizes survive): free
// vertices on the surface, vertices of feature and boundary sides along
// their side's path; feature and boundary nodes stay. A move is kept only if
// it does not turn a corner of its quads below the quality it had or the
// floor below. A vertex with a folded corner first tries the mean of the
// points that would make each of its quads a parallelogram, and keeps only a
// move that raises its worst corner. The points of quads still folded after
// that search around themselves for fewer folded quads, then a better worst
// corner (fandisk at 2000 quads: 17 -> 10 folded, 3holes 11 -> 8). A
// 180-degree chart corner no move of the grid opens; side_counts.h cuts
// such charts into blocks instead.
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/common/context.h"
#include "core/mesh/surface.h"

namespace wq {

struct QuadSmoothOptions {
  int iterations = 10;  // 0 = off
  // A move may lower its quads' worst scaled Jacobian, but not below this.
  double min_scaled_jacobian = 0.2;
  // Passes of untangling after the smoothing: the points of folded quads
  // search this many directions around them for a better worst corner.
  int untangle_passes = 10;
  int untangle_directions = 12;
};

// A feature or boundary side: its points slide along its polyline.
struct SmoothPath {
  std::vector<Eigen::Vector3d> polyline;  // mesh vertex positions
  std::vector<int> segment_faces;         // a mesh face beside each segment
  std::vector<int> points;                // in order, the two end points included
};

struct QuadSmoothInput {
  const TriMesh* mesh = nullptr;                   // the surface the points lie on (unit frame)
  std::vector<Eigen::Vector3d>* points = nullptr;  // moved in place
  std::vector<int>* vertex_face = nullptr;         // per point, updated with it
  const std::vector<std::array<int, 4>>* quads = nullptr;
  std::vector<uint8_t> fixed;  // per point: stays where it is
  // The inner points of a path move along it only; every other point that
  // is not fixed moves on the surface.
  std::vector<SmoothPath> paths;
};

struct QuadSmoothStats {
  long moves = 0, refused = 0;
  long untangle_moves = 0;  // moves of points of folded quads after the smoothing
};

QuadSmoothStats smooth_quads(QuadSmoothInput& in, const QuadSmoothOptions& options, StageContext& ctx);

}  // namespace wq
