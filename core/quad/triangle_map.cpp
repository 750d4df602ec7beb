#include "core/quad/triangle_map.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

#include "core/common/errors.h"
#include "core/field/geometry.h"
#include "core/solve/sparse_solver.h"

namespace wq {

using Vec2 = Eigen::Vector2d;

TriangleChartMap triangle_chart_map(const TriMesh& mesh, const ChartParameterization& param, int chart,
                                    int flat_corner) {
  const QuasiDualComplex& qd = param.complex;
  const Chart& ch = qd.charts[chart];
  TriangleChartMap out;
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

  // Fixed positions: side vertices by lambda, nodes at their corners.
  std::unordered_map<int, Vec2> fixed;
  for (int k = 0; k < 4; ++k) {
    const int e = ch.sides[k];
    const auto& vs = qd.edges[e].vertices;
    for (size_t i = 1; i + 1 < vs.size(); ++i) {
      const double l = param.edge_lambda[e][i];
      const double t = ch.reversed[k] ? 1.0 - l : l;
      fixed[vs[i]] = out.corner[k] + t * (out.corner[(k + 1) & 3] - out.corner[k]);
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
  return out;
}

}  // namespace wq
