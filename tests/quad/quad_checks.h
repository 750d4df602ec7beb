#pragma once
// Checks on extracted quad meshes shared by the quad tests.
#include <algorithm>
#include <array>

#include "core/mesh/surface.h"
#include "core/quad/scaled_jacobian.h"

namespace wq::testing {

// The lowest scaled Jacobian over the quads (1 for an empty mesh).
inline double worst_scaled_jacobian(const QuadMesh& m) {
  double worst = 1;
  for (auto fh : m.faces()) {
    std::array<Eigen::Vector3d, 4> q;
    int k = 0;
    for (auto v : m.fv_range(fh)) q[k++] = to_eigen(m.point(v));
    worst = std::min(worst, scaled_jacobian(q));
  }
  return worst;
}

}  // namespace wq::testing
