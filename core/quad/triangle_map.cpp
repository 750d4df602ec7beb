#include "core/quad/triangle_map.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <unordered_map>

#include "core/common/errors.h"
#include "core/field/geometry.h"
#include "core/solve/sparse_solver.h"

namespace wq {

using Vec2 = Eigen::Vector2d;

namespace {

// The chart's faces mapped into the convex domain whose corner k is
// out.corner[k] (set by the caller) and whose side k holds the point
// side_point(k, t) at side parameter t from corner k.
void map_into_domain(const TriMesh& mesh, const ChartParameterization& param, int chart,
                     const std::function<Vec2(int, double)>& side_point, OwnDomainMap& out) {
  const QuasiDualComplex& qd = param.complex;
  const Chart& ch = qd.charts[chart];
  // Fixed positions: side vertices by lambda, nodes at their corners.
  std::unordered_map<int, Vec2> fixed;
  for (int k = 0; k < 4; ++k) {
    const int e = ch.sides[k];
    const auto& vs = qd.edges[e].vertices;
    for (size_t i = 1; i + 1 < vs.size(); ++i) {
      const double l = param.edge_lambda[e][i];
      fixed[vs[i]] = side_point(k, ch.reversed[k] ? 1.0 - l : l);
    }
  }
  for (int k = 0; k < 4; ++k) fixed[qd.nodes[ch.corners[k]].vertex] = out.corner[k];
  // Every other vertex of the chart's faces is inside it (the chart is a
  // disk bounded by its sides).
  out.faces = ch.faces;
  std::sort(out.faces.begin(), out.faces.end());
  std::unordered_map<int, int> index;
  std::vector<int> interior;
  for (int f : out.faces)
    for (auto v : mesh.fv_range(mesh.face_handle(f)))
      if (!fixed.count(v.idx()) && index.emplace(v.idx(), static_cast<int>(interior.size())).second)
        interior.push_back(v.idx());
  const int n = static_cast<int>(interior.size());
  std::vector<Vec2> uv_of(n);
  if (n > 0) {
    std::vector<Eigen::Triplet<double>> trip;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 2);
    std::vector<std::pair<int, double>> w;
    for (int row = 0; row < n; ++row) {
      mean_value_weights(mesh, interior[row], w);
      double diag = 0;
      for (auto [k, wk] : w) {
        diag += wk;
        if (const auto it = index.find(k); it != index.end()) {
          trip.emplace_back(row, it->second, -wk);
        } else if (const auto b = fixed.find(k); b != fixed.end()) {
          rhs(row, 0) += wk * b->second.x();
          rhs(row, 1) += wk * b->second.y();
        } else {
          throw NumericalFailure("quads: vertex " + std::to_string(k) + " next to chart " + std::to_string(chart) +
                                 " is neither inside it nor on its sides");
        }
      }
      trip.emplace_back(row, row, diag);
    }
    SparseMatrix a(n, n);
    a.setFromTriplets(trip.begin(), trip.end());
    const Eigen::MatrixXd x = solve_lu(a, rhs, "quads: the triangle chart's map");
    for (int i = 0; i < n; ++i) uv_of[i] = Vec2(x(i, 0), x(i, 1));
  }
  out.face_uv.resize(out.faces.size());
  for (size_t i = 0; i < out.faces.size(); ++i) {
    int k = 0;
    for (auto v : mesh.fv_range(mesh.face_handle(out.faces[i]))) {
      const auto it = index.find(v.idx());
      out.face_uv[i][k++] = it != index.end() ? uv_of[it->second] : fixed.at(v.idx());
    }
  }
}

}  // namespace

OwnDomainMap triangle_chart_map(const TriMesh& mesh, const ChartParameterization& param, int chart,
                                    int flat_corner) {
  const QuasiDualComplex& qd = param.complex;
  const Chart& ch = qd.charts[chart];
  OwnDomainMap out;
  // Corners a, v (flat), b, x; the triangle a, b, x from the side lengths,
  // its apex kept at least a quarter of the base away from it.
  const int ka = (flat_corner + 3) & 3, kv = flat_corner, kb = (flat_corner + 1) & 3, kx = (flat_corner + 2) & 3;
  auto side_length = [&](int k) { return path_length(mesh, qd.edges[ch.sides[k]]); };
  const double av = side_length(ka), vb = side_length(kv), bx = side_length(kb), xa = side_length(kx);
  const double ab = av + vb;
  if (!(ab > 0) || !(bx > 0) || !(xa > 0))
    throw NumericalFailure("quads: chart " + std::to_string(chart) + " has a side of zero length");
  const double along = std::clamp((ab * ab + xa * xa - bx * bx) / (2 * ab), 0.0, ab);
  const double apex = std::max(std::sqrt(std::max(0.0, xa * xa - along * along)), 0.25 * ab);
  out.corner[ka] = Vec2(0, 0);
  out.corner[kv] = Vec2(av, 0);
  out.corner[kb] = Vec2(ab, 0);
  out.corner[kx] = Vec2(along, apex);
  map_into_domain(
      mesh, param, chart,
      [&](int k, double t) { return out.corner[k] + t * (out.corner[(k + 1) & 3] - out.corner[k]); }, out);
  return out;
}

DigonChartMap digon_chart_map(const TriMesh& mesh, const ChartParameterization& param, int chart,
                              const std::array<int, 2>& real_corners, const std::vector<int>& edge_count,
                              const std::array<int, 3>& cut) {
  const Chart& ch = param.complex.charts[chart];
  const auto [r0, r1] = real_corners;
  // Per side: its chain (A from r0, B from r1) and its offset along it, in quads.
  std::array<int, 4> offset{}, along{};
  int a_quads = 0, b_quads = 0;
  for (int k = r0; k != r1; k = (k + 1) & 3) offset[k] = a_quads, along[k] = 0, a_quads += edge_count[ch.sides[k]];
  for (int k = r1; k != r0; k = (k + 1) & 3) offset[k] = b_quads, along[k] = 1, b_quads += edge_count[ch.sides[k]];
  const auto [x1, y1, c] = cut;
  const int x2 = a_quads - x1, y2 = b_quads - y1;
  if (x1 < 1 || y1 < 1 || x2 < 1 || y2 < 1 || c < 1)
    throw NumericalFailure("quads: the cut of digon chart " + std::to_string(chart) + " does not fit its sides");
  // The kite of the triangles (r0, a, b) and (a, r1, b), a and b the cut's
  // ends, from their sides in quads: the cut upright at x = 0, the ends
  // found from their distances to a and b, kept within 0.4 of the cut's
  // length from its middle so the kite stays convex.
  DigonChartMap out;
  const double h = 0.5 * c;
  out.cut_on_a = Vec2(0, -h);
  out.cut_on_b = Vec2(0, h);
  auto end = [&](double to_a, double to_b, double side) {
    const double y = std::clamp((to_a * to_a - to_b * to_b) / (2.0 * c), -0.8 * h, 0.8 * h);
    const double x = std::sqrt(std::max(to_a * to_a - (y + h) * (y + h), 0.01 * c * c));
    return Vec2(side * x, y);
  };
  const Vec2 u = end(x1, y1, -1.0), w = end(x2, y2, 1.0);
  OwnDomainMap& m = out.map;
  m.corner[r0] = u;
  m.corner[r1] = w;
  // A point t quads along A (from r0) or B (from r1) on the kite.
  auto on_chain = [&](int chain, double t) -> Vec2 {
    if (chain == 0)
      return t <= x1 ? u + (t / x1) * (out.cut_on_a - u) : out.cut_on_a + ((t - x1) / x2) * (w - out.cut_on_a);
    return t <= y2 ? w + (t / y2) * (out.cut_on_b - w) : out.cut_on_b + ((t - y2) / y1) * (u - out.cut_on_b);
  };
  for (int k = 0; k < 4; ++k)
    if (k != r0 && k != r1) m.corner[k] = on_chain(along[k], offset[k]);
  map_into_domain(
      mesh, param, chart,
      [&](int k, double t) { return on_chain(along[k], offset[k] + t * edge_count[ch.sides[k]]); }, m);
  return out;
}

}  // namespace wq
