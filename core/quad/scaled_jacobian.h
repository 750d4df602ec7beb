#pragma once
// The scaled Jacobian of a quad, shared by the smoothing (which untangles by
// it) and the report (which counts inverted quads by it).
#include <array>

#include <Eigen/Core>

namespace wq {

// The minimum over the corners of (e1 x e2) . n / (|e1| |e2|), e1 and e2 the
// corner's edges (next, previous) and n the quad's unit normal from its
// diagonals. 1 for a rectangle, sin(angle) for a convex parallelogram,
// <= 0 for a folded quad. A quad without a normal, or a corner with an edge
// of zero length, gives `degenerate`: 0 for the report, which counts it as
// inverted; the untangling passes -1 so that it never moves a point onto one.
double scaled_jacobian(const std::array<Eigen::Vector3d, 4>& quad, double degenerate = 0.0);

}  // namespace wq
