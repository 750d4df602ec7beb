#include "core/quad/smooth.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "core/common/errors.h"
#include "core/field/geometry.h"
#include "core/mesh/closest_point.h"
#include "core/quad/scaled_jacobian.h"

namespace wq {

namespace {

using Vec3 = Eigen::Vector3d;

// Scaled Jacobian of corner k of quad p (CCW about n).
double corner_scaled_jacobian(const std::array<Vec3, 4>& p, int k, const Vec3& n) {
  const Vec3 a = p[(k + 1) & 3] - p[k], b = p[(k + 3) & 3] - p[k];
  const double la = a.norm(), lb = b.norm();
  if (!(la > 0) || !(lb > 0)) return -1;
  return a.cross(b).dot(n) / (la * lb);
}

}  // namespace

QuadSmoothStats smooth_quads(QuadSmoothInput& in, const QuadSmoothOptions& options, StageContext& ctx) {
  QuadSmoothStats stats;
  if (options.iterations <= 0 && options.untangle_passes <= 0) return stats;
  const TriMesh& mesh = *in.mesh;
  std::vector<Vec3>& pts = *in.points;
  std::vector<int>& vface = *in.vertex_face;
  const auto& quads = *in.quads;
  const size_t n = pts.size();
  if (in.fixed.size() != n || vface.size() != n)
    throw InvalidInput("quad smoothing: fixed flags or faces do not match the points");

  std::vector<Vec3> normals(mesh.n_faces());
  std::vector<TriangleTree::Primitive> tris(mesh.n_faces());
  for (auto f : mesh.faces()) {
    int k = 0;
    for (auto v : mesh.fv_range(f)) tris[f.idx()][k++] = to_eigen(mesh.point(v));
    normals[f.idx()] = face_normal(mesh, f);
  }
  const TriangleTree tree(std::move(tris));

  // Quad-edge neighbours and incident quads per point.
  std::vector<std::vector<int>> neighbours(n), incident(n);
  for (size_t q = 0; q < quads.size(); ++q)
    for (int k = 0; k < 4; ++k) {
      const int a = quads[q][k], b = quads[q][(k + 1) & 3];
      incident[a].push_back(static_cast<int>(q));
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
    }
  for (auto& nb : neighbours) {
    std::sort(nb.begin(), nb.end());
    nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
  }
  // Each inner path point's path and its neighbours along it.
  std::vector<int> path_of(n, -1);
  std::vector<std::array<int, 2>> along(n, {-1, -1});
  for (size_t e = 0; e < in.paths.size(); ++e) {
    const auto& ids = in.paths[e].points;
    for (size_t i = 1; i + 1 < ids.size(); ++i) {
      path_of[ids[i]] = static_cast<int>(e);
      along[ids[i]] = {ids[i - 1], ids[i + 1]};
    }
  }

  auto worst_corner = [&](int v) {
    double worst = std::numeric_limits<double>::infinity();
    for (int q : incident[v]) {
      std::array<Vec3, 4> p;
      for (int k = 0; k < 4; ++k) p[k] = pts[quads[q][k]];
      for (int k = 0; k < 4; ++k)
        worst = std::min(worst, corner_scaled_jacobian(p, k, normals[vface[quads[q][k]]]));
    }
    return worst;
  };

  // Where point v would go for `goal`: along its path, or onto the surface.
  // Returns the face it lands on; -1 for a path without segments; -2 for no
  // face near, or a face turned away from start_face (across a feature, or
  // the other side of a thin wall).
  auto project = [&](int v, const Vec3& goal, int start_face, Vec3& projected) {
    const int path = path_of[v];
    if (path >= 0) {
      const auto& poly = in.paths[path].polyline;
      double best = std::numeric_limits<double>::infinity();
      int face = -1;
      for (size_t s = 0; s + 1 < poly.size(); ++s) {
        const Vec3 q = closest_point_on_segment(goal, poly[s], poly[s + 1]);
        const double d = (q - goal).squaredNorm();
        if (d < best) {
          best = d;
          projected = q;
          face = in.paths[path].segment_faces[s];
        }
      }
      return face;
    }
    const ClosestHit hit = tree.closest(goal, 1.01 * (goal - pts[v]).norm() + 1e-12);
    if (hit.index < 0 || normals[hit.index].dot(normals[start_face]) < 0.5) return -2;
    projected = hit.point;
    return hit.index;
  };

  for (int it = 0; it < options.iterations; ++it) {
    ctx.check_cancelled();
    long moved = 0;
    for (size_t i = 0; i < n; ++i) {
      const int v = static_cast<int>(i);
      if (in.fixed[v] || neighbours[v].empty()) continue;
      const int path = path_of[v];
      Vec3 mean = Vec3::Zero();
      if (path >= 0) {
        mean = 0.5 * (pts[along[v][0]] + pts[along[v][1]]);
      } else {
        for (int k : neighbours[v]) mean += pts[k];
        mean /= static_cast<double>(neighbours[v].size());
      }
      const Vec3 start = pts[v];
      const int start_face = vface[v];
      const double before = worst_corner(v);
      // A folded corner is rarely unfolded by the mean of the neighbours (a
      // fan of squeezed quads keeps pulling it back); the mean of the points
      // that would make each incident quad a parallelogram opens them all.
      // Such a vertex tries that first and keeps only a move that improves it.
      const bool folded = before <= 0;
      std::array<Vec3, 2> targets;
      int n_targets = 0;
      if (folded) {
        Vec3 parallelogram = Vec3::Zero();
        for (int q : incident[v]) {
          int k = 0;
          while (quads[q][k] != v) ++k;
          parallelogram += pts[quads[q][(k + 1) & 3]] + pts[quads[q][(k + 3) & 3]] - pts[quads[q][(k + 2) & 3]];
        }
        targets[n_targets++] = parallelogram / static_cast<double>(incident[v].size());
      }
      targets[n_targets++] = mean;
      // The whole step, else a half or a quarter of it: near a feature the
      // mean can project onto the face across it, and a shorter step stays.
      bool accepted = false, settled = false;
      for (int ti = 0; ti < n_targets && !accepted; ++ti) {
        for (double fraction : {1.0, 0.5, 0.25}) {
          const Vec3 goal = start + fraction * (targets[ti] - start);
          Vec3 projected;
          const int face = project(v, goal, start_face, projected);
          if (face == -2) continue;
          if (face < 0 || (projected - start).squaredNorm() <= 1e-24) {
            settled = true;
            break;
          }
          pts[v] = projected;
          vface[v] = face;
          const double after = worst_corner(v);
          if (folded ? after > before : after >= std::min(before, options.min_scaled_jacobian)) {
            accepted = true;
            break;
          }
          pts[v] = start;
          vface[v] = start_face;
        }
      }
      if (!accepted) {
        if (!settled) ++stats.refused;
        continue;
      }
      ++moved;
    }
    stats.moves += moved;
    if (moved == 0) break;
  }

  // Untangling: the points of quads still folded search around themselves
  // (a pattern search in the tangent plane, shrinking steps) for fewer folded
  // quads, then a better worst corner. The means above pull a fold between
  // squeezed fans back where it was. Folded is as the report counts it, by
  // the quad's own normal: a quad bent over a crease is not folded, though
  // its corners on one side are against the other side's surface normal.
  const auto quad_worst = [&](int q) {
    return scaled_jacobian({pts[quads[q][0]], pts[quads[q][1]], pts[quads[q][2]], pts[quads[q][3]]}, -1.0);
  };
  const auto score_of_point = [&](int v) {
    std::pair<int, double> score{0, std::numeric_limits<double>::infinity()};
    for (int q : incident[v]) {
      const double worst = quad_worst(q);
      score.first -= worst <= 0;
      score.second = std::min(score.second, worst);
    }
    return score;
  };
  for (int pass = 0; pass < options.untangle_passes; ++pass) {
    ctx.check_cancelled();
    std::vector<int> points;
    for (size_t q = 0; q < quads.size(); ++q)
      if (quad_worst(static_cast<int>(q)) <= 0)
        for (int v : quads[q]) points.push_back(v);
    std::sort(points.begin(), points.end());
    points.erase(std::unique(points.begin(), points.end()), points.end());
    long moved = 0;
    for (int v : points) {
      if (in.fixed[v] || neighbours[v].empty()) continue;
      const Vec3 start = pts[v];
      const int start_face = vface[v];
      double reach = 0;
      for (int k : neighbours[v]) reach += (pts[k] - start).norm();
      reach /= static_cast<double>(neighbours[v].size());
      const Vec3 nrm = normals[start_face];
      const Vec3 u = (std::abs(nrm.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(nrm).normalized();
      const Vec3 w = nrm.cross(u);
      std::pair<int, double> best = score_of_point(v);
      Vec3 best_point = start;
      int best_face = start_face;
      for (double radius = 0.25 * reach; radius > 0.01 * reach; radius *= 0.5) {
        for (int d = 0; d < options.untangle_directions; ++d) {
          const double a = 2 * kPi * d / options.untangle_directions;
          Vec3 projected;
          const int face = project(v, best_point + radius * (std::cos(a) * u + std::sin(a) * w), start_face, projected);
          if (face < 0) continue;
          pts[v] = projected;
          vface[v] = face;
          const std::pair<int, double> score = score_of_point(v);
          if (score > best) {
            best = score;
            best_point = projected;
            best_face = face;
          }
        }
        pts[v] = best_point;
        vface[v] = best_face;
      }
      if (best_point != start) ++moved;
    }
    stats.untangle_moves += moved;
    if (moved == 0) break;
  }
  return stats;
}

}  // namespace wq
