#include "core/quad/scaled_jacobian.h"

#include <algorithm>

#include <Eigen/Geometry>

namespace wq {

double scaled_jacobian(const std::array<Eigen::Vector3d, 4>& q, double degenerate) {
  Eigen::Vector3d n = (q[2] - q[0]).cross(q[3] - q[1]);
  const double nn = n.norm();
  if (nn <= 0) return degenerate;
  n /= nn;
  double worst = 1.0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d e1 = q[(i + 1) % 4] - q[i];
    const Eigen::Vector3d e2 = q[(i + 3) % 4] - q[i];
    const double l = e1.norm() * e2.norm();
    const double sj = l > 0 ? e1.cross(e2).dot(n) / l : degenerate;
    worst = std::min(worst, sj);
  }
  return worst;
}

}  // namespace wq
