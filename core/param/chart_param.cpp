// ALGORITHM.md §7: chart domains from the size fields, the transitions of
// eq. 23, Step 0 (per-chart Floater mean-value maps with arc-length sides),
// and the relaxation with sliding sides behind an acceptance test.
#include "core/param/chart_param.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <string>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "core/common/errors.h"
#include "core/field/geometry.h"
#include "core/param/chart_topology.h"
#include "core/solve/sparse_solver.h"

namespace wq {

namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

Vec2 unit_corner(int k) {
  switch (k & 3) {
    case 0: return {0, 0};
    case 1: return {1, 0};
    case 2: return {1, 1};
    default: return {0, 1};
  }
}

// Inward normal of side k of the unit square.
Vec2 unit_inward_normal(int k) {
  switch (k & 3) {
    case 0: return {0, 1};
    case 1: return {-1, 0};
    case 2: return {0, -1};
    default: return {1, 0};
  }
}

// Position of a point of the domain as an affine expression of the unknowns:
// constant + sum coefficient * x[index].
struct AffineExpr {
  Vec2 constant = Vec2::Zero();
  std::vector<std::pair<int, Vec2>> terms;
};

void transform(AffineExpr& e, const ChartTransition& t) {
  e.constant = t.apply(e.constant);
  for (auto& term : e.terms) term.second = t.linear * term.second;
}

const ChartTransition* find_transition(const ChartParameterization& p, int edge, int from,
                                       int to) {
  const EdgeIncidence& inc = p.edge_incidence[edge];
  if (inc.chart[0] == to && inc.chart[1] == from) return &inc.to_first;
  if (inc.chart[0] == from && inc.chart[1] == to) return &inc.to_second;
  return nullptr;
}

Vec2 scaled(const ChartDomain& d, const Vec2& x) { return {x.x() * d.width, x.y() * d.height}; }

// Lambda of side vertex (edge, index) as chart c's side k reads it: from
// corner k to corner k+1.
double chart_lambda(const ChartTopology& topo, const std::vector<std::vector<double>>& lambda,
                    int chart, int side, int edge, int index) {
  const double l = lambda[edge][index];
  return topo.side_reversed[chart][side] ? 1.0 - l : l;
}

struct Step0 {
  std::vector<Vec2> interior_uv;  // per mesh vertex (unit square of its chart)
};

// Unit-square (or scaled) position of mesh vertex v in chart c.
Vec2 vertex_uv(const TriMesh&, const ChartTopology& topo, const QuasiDualComplex& qd,
               const std::vector<std::vector<double>>& lambda, const std::vector<Vec2>& interior,
               const ChartDomain& dom, int v, int c) {
  const VertexRole& r = topo.role[v];
  if (r.node >= 0) {
    const Chart& ch = qd.charts[c];
    for (int k = 0; k < 4; ++k)
      if (ch.corners[k] == r.node) return scaled(dom, unit_corner(k));
  } else if (r.edge >= 0) {
    const int side = topo.side_of_edge(c, r.edge);
    if (side >= 0) {
      const double l = chart_lambda(topo, lambda, c, side, r.edge, r.index);
      return scaled(dom, unit_corner(side) + l * (unit_corner(side + 1) - unit_corner(side)));
    }
  } else if (r.chart == c) {
    return scaled(dom, interior[v]);
  }
  std::ostringstream msg;
  msg << "param: vertex " << v << " is not in chart " << c;
  throw NumericalFailure(msg.str());
}

std::vector<std::vector<double>> arc_length_lambda(const TriMesh& mesh,
                                                   const QuasiDualComplex& qd) {
  std::vector<std::vector<double>> lambda(qd.edges.size());
  for (size_t e = 0; e < qd.edges.size(); ++e) {
    const auto& vs = qd.edges[e].vertices;
    std::vector<double>& l = lambda[e];
    l.assign(vs.size(), 0.0);
    for (size_t i = 1; i < vs.size(); ++i)
      l[i] = l[i - 1] + (mesh.point(mesh.vertex_handle(vs[i])) -
                         mesh.point(mesh.vertex_handle(vs[i - 1])))
                            .norm();
    const double total = l.back();
    if (!(total > 0)) {
      std::ostringstream msg;
      msg << "param: quasi-dual edge " << e << " has zero length";
      throw NumericalFailure(msg.str());
    }
    for (double& x : l) x /= total;
    l.back() = 1.0;
  }
  return lambda;
}

// Step 0: one sparse solve for every chart's interior at once (the charts
// are independent blocks); boundaries on the unit square by lambda.
std::vector<Vec2> floater_maps(const TriMesh& mesh, const ChartTopology& topo,
                               const QuasiDualComplex& qd,
                               const std::vector<std::vector<double>>& lambda,
                               StageContext& ctx) {
  const int nv = static_cast<int>(mesh.n_vertices());
  std::vector<int> index(nv, -1);
  int n = 0;
  for (int v = 0; v < nv; ++v)
    if (topo.role[v].chart >= 0) index[v] = n++;
  std::vector<Vec2> uv(nv, Vec2::Zero());
  if (n == 0) return uv;
  const ChartDomain unit;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(7 * static_cast<size_t>(n));
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 2);
  std::vector<std::pair<int, double>> w;
  for (int v = 0; v < nv; ++v) {
    const int row = index[v];
    if (row < 0) continue;
    if ((row & 1023) == 0) ctx.check_cancelled();
    const int c = topo.role[v].chart;
    mean_value_weights(mesh, v, w);
    double diag = 0;
    for (auto [k, wk] : w) {
      diag += wk;
      if (index[k] >= 0) {
        trip.emplace_back(row, index[k], -wk);
      } else {
        const Vec2 b = vertex_uv(mesh, topo, qd, lambda, uv, unit, k, c);
        rhs(row, 0) += wk * b.x();
        rhs(row, 1) += wk * b.y();
      }
    }
    trip.emplace_back(row, row, diag);
  }
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(trip.begin(), trip.end());
  a.makeCompressed();
  const Eigen::MatrixXd x = solve_lu(a, rhs, "param: the Floater system");
  for (int v = 0; v < nv; ++v)
    if (index[v] >= 0) uv[v] = Vec2(x(index[v], 0), x(index[v], 1));
  return uv;
}

// Per-face corner coordinates in the chart domains.
void fill_face_uv(const TriMesh& mesh, const ChartTopology& topo, const QuasiDualComplex& qd,
                  const std::vector<std::vector<double>>& lambda,
                  const std::vector<Vec2>& interior_scaled_or_unit,
                  const std::vector<ChartDomain>& interior_domain,
                  const std::vector<ChartDomain>& boundary_domain, ChartParameterization& out) {
  out.face_uv.assign(mesh.n_faces(), {});
  for (auto f : mesh.faces()) {
    const int c = topo.face_chart[f.idx()];
    int k = 0;
    for (auto v : f.vertices()) {
      const VertexRole& r = topo.role[v.idx()];
      if (r.chart >= 0)
        out.face_uv[f.idx()][k] = scaled(interior_domain[c], interior_scaled_or_unit[v.idx()]);
      else
        out.face_uv[f.idx()][k] = vertex_uv(mesh, topo, qd, lambda, interior_scaled_or_unit,
                                            boundary_domain[c], v.idx(), c);
      ++k;
    }
  }
}

// ALGORITHM.md §7 "Chart domains", made gauge-invariant: each edge of the
// chart votes its mu to the domain axis its X[e] runs along (measured
// against the Step 0 map's gradients in one of the chart's faces) and its
// eta to the other, so the per-edge representative of the cross does not
// matter.
std::vector<ChartDomain> chart_domains(const TriMesh& mesh, const FieldResult& fields,
                                       const ChartTopology& topo, const QuasiDualComplex& qd,
                                       const std::vector<std::array<Vec2, 3>>& unit_uv) {
  const size_t nc = qd.charts.size();
  std::vector<double> wsum(nc, 0), hsum(nc, 0), count(nc, 0);
  const bool have_sizes = fields.sizes.log_mu.size() == mesh.n_edges() &&
                          fields.sizes.log_eta.size() == mesh.n_edges() &&
                          fields.frames.angle.size() == mesh.n_edges();
  if (!have_sizes)
    throw InvalidInput("param: the size fields do not match the mesh (" +
                       std::to_string(fields.sizes.log_mu.size()) + " sizes for " +
                       std::to_string(mesh.n_edges()) + " edges)");
  for (auto e : mesh.edges()) {
    // Each chart holding the edge votes once, from one of its faces.
    for (int side = 0; side < 2; ++side) {
      const auto h = e.halfedge(side);
      if (h.is_boundary()) continue;
      const auto f = h.face();
      const int c = topo.face_chart[f.idx()];
      const auto o = h.opp();
      if (side == 1 && !o.is_boundary() && topo.face_chart[o.face().idx()] == c) continue;
      Vec3 p[3];
      Vec2 q[3];
      int k = 0;
      for (auto v : f.vertices()) {
        p[k] = to_eigen(mesh.point(v));
        q[k] = unit_uv[f.idx()][k];
        ++k;
      }
      Vec3 n = (p[1] - p[0]).cross(p[2] - p[0]);
      const double area2 = n.norm();
      if (!(area2 > 0)) continue;
      n /= area2;
      Vec3 gu = Vec3::Zero(), gv = Vec3::Zero();
      for (int i = 0; i < 3; ++i) {
        const Vec3 grad_b = n.cross(p[(i + 2) % 3] - p[(i + 1) % 3]) / area2;
        gu += q[i].x() * grad_b;
        gv += q[i].y() * grad_b;
      }
      const auto h0 = e.halfedge(0);
      Vec3 ehat = to_eigen(mesh.point(h0.to())) - to_eigen(mesh.point(h0.from()));
      const double len = ehat.norm();
      if (!(len > 0)) continue;
      ehat /= len;
      const double psi = fields.frames.angle[e.idx()];
      const Vec3 x = std::cos(psi) * ehat + std::sin(psi) * n.cross(ehat);
      const double nu = gu.norm(), nvv = gv.norm();
      if (!(nu > 0) || !(nvv > 0)) continue;
      const double along_u = std::abs(x.dot(gu)) / nu;
      const double along_v = std::abs(x.dot(gv)) / nvv;
      const double mu = std::exp(fields.sizes.log_mu[e.idx()]);
      const double eta = std::exp(fields.sizes.log_eta[e.idx()]);
      if (along_u >= along_v) {
        wsum[c] += mu;
        hsum[c] += eta;
      } else {
        wsum[c] += eta;
        hsum[c] += mu;
      }
      count[c] += 1;
    }
  }
  std::vector<ChartDomain> dom(nc);
  for (size_t c = 0; c < nc; ++c) {
    if (count[c] == 0) {
      // Every face of the Step 0 map is degenerate along u or v (a strip of
      // faces with all vertices on the chart's sides): the sides' lengths.
      double side[4];
      for (int k = 0; k < 4; ++k) side[k] = path_length(mesh, qd.edges[qd.charts[c].sides[k]]);
      wsum[c] = 0.5 * (side[0] + side[2]);
      hsum[c] = 0.5 * (side[1] + side[3]);
      count[c] = 1;
    }
    if (!(wsum[c] > 0) || !(hsum[c] > 0) || !std::isfinite(wsum[c]) || !std::isfinite(hsum[c])) {
      std::ostringstream msg;
      msg << "param: chart " << c << " has no usable size samples (" << count[c] << " samples, width sum "
          << wsum[c] << ", height sum " << hsum[c] << ", " << qd.charts[c].faces.size() << " faces)";
      throw NumericalFailure(msg.str());
    }
    dom[c].width = wsum[c] / count[c];
    dom[c].height = hsum[c] / count[c];
  }
  return dom;
}

// Unit-square rigid map taking chart `from`'s side onto chart `to`'s side
// of the same quasi-dual edge, with `from` outside `to`.
ChartTransition make_transition(const QuasiDualComplex& qd, const std::vector<ChartDomain>& dom,
                                int edge, int from, int from_side, int to, int to_side) {
  const Chart& cf = qd.charts[from];
  const Chart& ct = qd.charts[to];
  const int a = cf.corners[from_side], b = cf.corners[(from_side + 1) & 3];
  auto corner_index = [&](const Chart& c, int node) {
    for (int k = 0; k < 4; ++k)
      if (c.corners[k] == node) return k;
    return -1;
  };
  const int ia = corner_index(ct, a), ib = corner_index(ct, b);
  const Vec2 pa_from = unit_corner(from_side), pb_from = unit_corner(from_side + 1);
  const Vec2 pa_to = unit_corner(ia), pb_to = unit_corner(ib);
  Eigen::Matrix2d src, dst;
  src.col(0) = pb_from - pa_from;
  src.col(1) = unit_inward_normal(from_side);
  dst.col(0) = pb_to - pa_to;
  dst.col(1) = -unit_inward_normal(to_side);
  ChartTransition t;
  t.edge = edge;
  t.from_chart = from;
  t.to_chart = to;
  t.from_side = from_side;
  t.to_side = to_side;
  t.rigid = (dst * src.inverse()).array().round().matrix();
  t.rigid_translation = pa_to - t.rigid * pa_from;
  const Eigen::Matrix2d s_to = Eigen::Vector2d(dom[to].width, dom[to].height).asDiagonal();
  const Eigen::Matrix2d s_from_inv =
      Eigen::Vector2d(1.0 / dom[from].width, 1.0 / dom[from].height).asDiagonal();
  t.linear = s_to * t.rigid * s_from_inv;
  t.translation = s_to * t.rigid_translation;
  return t;
}

// Faces per chart whose orientation disagrees with the chart's (area below
// -tol relative to the domain) and that are degenerate (|area| <= tol).
struct ChartBadFaces {
  std::vector<int> flipped, degenerate;
};
ChartBadFaces bad_faces_per_chart(const ChartParameterization& p, double tol) {
  ChartBadFaces b;
  b.flipped.assign(p.domains.size(), 0);
  b.degenerate.assign(p.domains.size(), 0);
  for (size_t f = 0; f < p.face_uv.size(); ++f) {
    const int c = p.face_chart[f];
    const auto& q = p.face_uv[f];
    const double a = 0.5 * ((q[1] - q[0]).x() * (q[2] - q[0]).y() -
                            (q[1] - q[0]).y() * (q[2] - q[0]).x()) *
                     p.chart_orientation[c];
    const double ref = p.domains[c].width * p.domains[c].height;
    if (!(a >= -tol * ref)) ++b.flipped[c];
    else if (a <= tol * ref) ++b.degenerate[c];
  }
  return b;
}

// One solve of the relaxation (ALGORITHM.md §7, with the chart sides kept on
// their mesh paths): chart-interior vertices are mean-value averages of
// their neighbours and the side vertices of unpinned quasi-dual edges
// (feature and boundary sides included) slide along their side, balancing
// the tangential component of their whole one-ring, with the neighbours in
// the adjacent chart mapped through the transition of eq. 23. Corners and
// pinned sides stay at their current parameters. Returns false when the
// system cannot be solved; else the candidate, whose interiors are the
// Floater maps of its sides.
bool solve_relaxation(const TriMesh& mesh, const ChartTopology& topo, const QuasiDualComplex& qd,
                      const ChartParameterization& p, const std::vector<char>& pinned,
                      ChartParameterization& cand, StageContext& ctx) {
  const int nv = static_cast<int>(mesh.n_vertices());
  std::vector<int> unknown(nv, -1);  // first unknown of v (2 for interior, 1 for a sliding side vertex)
  int n = 0;
  for (int v = 0; v < nv; ++v) {
    const VertexRole& r = topo.role[v];
    if (r.chart >= 0) {
      unknown[v] = n;
      n += 2;
    } else if (r.edge >= 0 && !pinned[r.edge]) {
      unknown[v] = n;
      n += 1;
    }
  }
  if (n == 0) return false;

  // Vertex v's position in chart c (v must be in c) as an affine expression.
  auto expr_in = [&](int v, int c) {
    AffineExpr e;
    const VertexRole& r = topo.role[v];
    const ChartDomain& d = p.domains[c];
    if (r.chart >= 0) {
      if (r.chart != c) throw NumericalFailure("param: relaxation met a vertex outside its chart");
      e.terms.push_back({unknown[v], Vec2(1, 0)});
      e.terms.push_back({unknown[v] + 1, Vec2(0, 1)});
    } else if (r.edge >= 0) {
      const int side = topo.side_of_edge(c, r.edge);
      if (side < 0) throw NumericalFailure("param: relaxation met a side outside its chart");
      const Vec2 c0 = scaled(d, unit_corner(side));
      const Vec2 dir = scaled(d, unit_corner(side + 1) - unit_corner(side));
      const bool reversed = topo.side_reversed[c][side];
      if (pinned[r.edge]) {
        const double l = p.edge_lambda[r.edge][r.index];
        e.constant = c0 + (reversed ? 1.0 - l : l) * dir;
      } else if (reversed) {
        e.constant = c0 + dir;
        e.terms.push_back({unknown[v], -dir});
      } else {
        e.constant = c0;
        e.terms.push_back({unknown[v], dir});
      }
    } else {
      const Chart& ch = qd.charts[c];
      int k = 0;
      while (k < 4 && ch.corners[k] != r.node) ++k;
      if (k == 4) throw NumericalFailure("param: relaxation met a corner outside its chart");
      e.constant = scaled(d, unit_corner(k));
    }
    return e;
  };

  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<size_t>(n) * 16);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  std::vector<std::pair<int, double>> w;
  auto add_row = [&](int row, const Vec2& dir, double weight, const AffineExpr& e) {
    for (const auto& [idx, coef] : e.terms) trip.emplace_back(row, idx, weight * dir.dot(coef));
    rhs[row] -= weight * dir.dot(e.constant);
  };
  for (int v = 0; v < nv; ++v) {
    if (unknown[v] < 0) continue;
    if ((v & 1023) == 0) ctx.check_cancelled();
    const VertexRole& r = topo.role[v];
    mean_value_weights(mesh, v, w);
    if (r.chart >= 0) {
      const int c = r.chart;
      const AffineExpr self = expr_in(v, c);
      for (int axis = 0; axis < 2; ++axis) {
        const int row = unknown[v] + axis;
        const Vec2 dir = axis == 0 ? Vec2(1, 0) : Vec2(0, 1);
        for (auto [k, wk] : w) {
          add_row(row, dir, wk, expr_in(k, c));
          add_row(row, dir, -wk, self);
        }
      }
      continue;
    }
    // Side vertex: the tangential balance in the first chart of its edge.
    const EdgeIncidence& inc = p.edge_incidence[r.edge];
    const int alpha = inc.chart[0];
    const int side = inc.side[0];
    const ChartDomain& d = p.domains[alpha];
    Vec2 tangent = scaled(d, unit_corner(side + 1) - unit_corner(side));
    tangent.normalize();
    const AffineExpr self = expr_in(v, alpha);
    const auto vh = mesh.vertex_handle(v);
    for (auto h : mesh.voh_range(vh)) {
      const int k = h.to().idx();
      double wk = 0;
      for (auto [kk, ww] : w)
        if (kk == k) wk = ww;
      // The chart the edge v-k lies in: alpha if either face is alpha's.
      const int fl = h.is_boundary() ? -1 : topo.face_chart[h.face().idx()];
      const int fr = h.opp().is_boundary() ? -1 : topo.face_chart[h.opp().face().idx()];
      AffineExpr ek;
      if (fl == alpha || fr == alpha) {
        ek = expr_in(k, alpha);
      } else {
        const int beta = fl >= 0 ? fl : fr;
        const ChartTransition* t = find_transition(p, r.edge, beta, alpha);
        if (!t) throw NumericalFailure("param: relaxation found no transition across an edge");
        ek = expr_in(k, beta);
        transform(ek, *t);
      }
      add_row(unknown[v], tangent, wk, ek);
      add_row(unknown[v], tangent, -wk, self);
    }
  }
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(trip.begin(), trip.end());
  a.makeCompressed();
  Eigen::VectorXd x;
  try {
    x = solve_lu(a, rhs, "param: the relaxation system");
  } catch (const NumericalFailure& e) {
    ctx.log().warn("{}; keeping Step 0", e.what());
    return false;
  }
  cand = p;
  for (size_t e = 0; e < qd.edges.size(); ++e) {
    if (pinned[e]) continue;
    const auto& vs = qd.edges[e].vertices;
    for (size_t i = 1; i + 1 < vs.size(); ++i) cand.edge_lambda[e][i] = x[unknown[vs[i]]];
  }
  std::vector<Vec2> interior(nv, Vec2::Zero());
  for (int v = 0; v < nv; ++v)
    if (topo.role[v].chart >= 0) {
      const ChartDomain& d = p.domains[topo.role[v].chart];
      interior[v] = Vec2(x[unknown[v]] / d.width, x[unknown[v] + 1] / d.height);
    }
  fill_face_uv(mesh, topo, qd, cand.edge_lambda, interior, p.domains, p.domains, cand);
  return true;
}

// The relaxation behind the acceptance test (ALGORITHM.md §7), per side
// rather than all or nothing: a quasi-dual edge whose side parameter comes
// out non-monotone, and every side of a chart that gains flipped or
// degenerate faces, is pinned at its Step 0 parameters, and the rest is
// solved again, up to max_relaxation_rounds solves. Interiors are Floater
// maps of their sides, so monotone sides leave only the faces with all
// corners on the boundary to check. Returns false (leaving `p` untouched)
// when no side could slide.
bool relax_sides(const TriMesh& mesh, const ChartTopology& topo, const QuasiDualComplex& qd,
                 const ParamOptions& options, ChartParameterization& p, StageContext& ctx) {
  const size_t ne = qd.edges.size();
  std::vector<char> pinned(ne, 0);
  const ChartBadFaces before = bad_faces_per_chart(p, options.flip_tolerance);
  for (int round = 1; round <= options.max_relaxation_rounds; ++round) {
    ChartParameterization cand;
    if (!solve_relaxation(mesh, topo, qd, p, pinned, cand, ctx)) return false;
    int newly_pinned = 0;
    for (size_t e = 0; e < ne; ++e) {
      if (pinned[e]) continue;
      const auto& l = cand.edge_lambda[e];
      for (size_t i = 1; i < l.size(); ++i)
        if (!(l[i] > l[i - 1])) {
          pinned[e] = 1;
          ++newly_pinned;
          break;
        }
    }
    if (newly_pinned == 0) {
      const ChartBadFaces after = bad_faces_per_chart(cand, options.flip_tolerance);
      for (size_t c = 0; c < qd.charts.size(); ++c) {
        if (after.flipped[c] == 0 && after.degenerate[c] <= before.degenerate[c]) continue;
        for (int k = 0; k < 4; ++k) {
          const int e = qd.charts[c].sides[k];
          if (!pinned[e]) {
            pinned[e] = 1;
            ++newly_pinned;
          }
        }
      }
    }
    const int total_pinned = static_cast<int>(std::count(pinned.begin(), pinned.end(), 1));
    if (newly_pinned == 0) {
      cand.relaxation_rounds = round;
      cand.pinned_sides = total_pinned;
      p = std::move(cand);
      ctx.log().info("param: relaxation accepted after {} solve(s), {} of {} quasi-dual edges kept at Step 0",
                     round, total_pinned, ne);
      return true;
    }
    if (total_pinned == static_cast<int>(ne)) break;
  }
  ctx.log().info("param: relaxation rejected (no side slides monotonically within {} solves)",
                 options.max_relaxation_rounds);
  return false;
}

}  // namespace

ChartParameterization parameterize_charts(const Surface& surface, const FieldResult& fields,
                                          const QuasiDualComplex& complex,
                                          const ParamOptions& options, StageContext& ctx) {
  const TriMesh& mesh = surface.mesh;
  ctx.progress(0.0, "charts");
  ChartTopology topo = analyze_charts(mesh, complex);
  ChartParameterization p;
  p.complex = complex;
  for (size_t c = 0; c < complex.charts.size(); ++c)
    for (int k = 0; k < 4; ++k) p.complex.charts[c].reversed[k] = topo.side_reversed[c][k];
  p.complex.face_chart = topo.face_chart;
  p.face_chart = topo.face_chart;
  p.chart_orientation = topo.orientation;
  p.edge_lambda = arc_length_lambda(mesh, complex);

  ctx.progress(0.1, "Step 0: Floater maps");
  const std::vector<Vec2> unit_interior = floater_maps(mesh, topo, complex, p.edge_lambda, ctx);
  const std::vector<ChartDomain> unit_dom(complex.charts.size());
  fill_face_uv(mesh, topo, complex, p.edge_lambda, unit_interior, unit_dom, unit_dom, p);

  ctx.progress(0.5, "domains and transitions");
  p.domains = chart_domains(mesh, fields, topo, complex, p.face_uv);
  fill_face_uv(mesh, topo, complex, p.edge_lambda, unit_interior, p.domains, p.domains, p);

  p.edge_incidence.resize(complex.edges.size());
  for (size_t e = 0; e < complex.edges.size(); ++e) {
    EdgeIncidence& inc = p.edge_incidence[e];
    inc.chart = topo.edge_charts[e];
    inc.side = topo.edge_sides[e];
    if (inc.chart[0] >= 0 && inc.chart[1] >= 0) {
      const int ei = static_cast<int>(e);
      inc.to_first = make_transition(complex, p.domains, ei, inc.chart[1], inc.side[1],
                                     inc.chart[0], inc.side[0]);
      inc.to_second = make_transition(complex, p.domains, ei, inc.chart[0], inc.side[0],
                                      inc.chart[1], inc.side[1]);
    }
  }
  const ChartBadFaces step0_bad = bad_faces_per_chart(p, options.flip_tolerance);
  const int step0_flipped = std::accumulate(step0_bad.flipped.begin(), step0_bad.flipped.end(), 0);
  if (step0_flipped > 0) {
    std::ostringstream msg;
    msg << "param: the Step 0 map has " << step0_flipped << " flipped faces";
    throw NumericalFailure(msg.str());
  }
  p.used_fallback = true;
  if (options.relax && options.max_relaxation_rounds > 0) {
    ctx.progress(0.6, "relaxation");
    if (relax_sides(mesh, topo, complex, options, p, ctx)) p.used_fallback = false;
  }
  ctx.progress(1.0, "done");
  return p;
}

NodeHolonomy node_holonomy(const ChartParameterization& param, int node) {
  NodeHolonomy hol;
  const QuasiDualComplex& qd = param.complex;
  if (node < 0 || node >= static_cast<int>(qd.nodes.size()))
    throw InvalidInput("node_holonomy: node " + std::to_string(node) + " out of range");
  auto corner_of = [&](int c) {
    for (int k = 0; k < 4; ++k)
      if (qd.charts[c].corners[k] == node) return k;
    return -1;
  };
  for (size_t c = 0; c < qd.charts.size(); ++c)
    if (corner_of(static_cast<int>(c)) >= 0) {
      ++hol.valence;
      if (hol.start_chart < 0) hol.start_chart = static_cast<int>(c);
    }
  if (hol.start_chart < 0) return hol;
  const int c0 = hol.start_chart;
  const int k0 = corner_of(c0);
  int c = c0;
  int leave = (k0 + 3) & 3;  // the side ending at the node
  const int arrive_back = k0;
  Eigen::Matrix2d rigid = Eigen::Matrix2d::Identity(), linear = Eigen::Matrix2d::Identity();
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  for (int step = 0; step <= hol.valence + 1; ++step) {
    const int e = qd.charts[c].sides[leave];
    const EdgeIncidence& inc = param.edge_incidence[e];
    int next = -1, next_side = -1;
    for (int i = 0; i < 2; ++i)
      if (inc.chart[i] >= 0 && !(inc.chart[i] == c && inc.side[i] == leave)) {
        next = inc.chart[i];
        next_side = inc.side[i];
      }
    if (next < 0) return hol;  // open fan
    const ChartTransition* tr = find_transition(param, e, next, c);
    if (!tr) return hol;
    // H <- H o phi_{next -> c}
    t = linear * tr->translation + t;
    linear = linear * tr->linear;
    rigid = rigid * tr->rigid;
    c = next;
    if (c == c0 && next_side == arrive_back) {
      hol.closed = true;
      hol.rigid = rigid;
      hol.linear = linear;
      hol.translation = t;
      return hol;
    }
    const int m = corner_of(c);
    leave = (next_side == m) ? ((m + 3) & 3) : m;
  }
  return hol;
}

}  // namespace wq
