#include "core/field/cross_field.h"

#include <cmath>
#include <complex>
#include <random>

#include "core/common/errors.h"
#include "core/field/curvature.h"
#include "core/field/geometry.h"
#include "core/field/tangent_space.h"
#include "core/solve/sparse_solver.h"

namespace wq {

using cd = std::complex<double>;

double CrossField::index_sum() const {
  double s = 0;
  for (const auto& x : singularities) s += x.index;
  return s;
}

namespace {

// Adds the complex entry z at (row r, column c) as its real 2x2 block.
void add_block(std::vector<Eigen::Triplet<double>>& t, int r, int c, cd z) {
  t.emplace_back(2 * r, 2 * c, z.real());
  t.emplace_back(2 * r, 2 * c + 1, -z.imag());
  t.emplace_back(2 * r + 1, 2 * c, z.imag());
  t.emplace_back(2 * r + 1, 2 * c + 1, z.real());
}

}  // namespace

std::vector<double> curvature_coherence(const TriMesh& m, const TangentSpaces& ts, const CurvatureField& k,
                                        double length, const std::vector<uint8_t>& skip_edges) {
  const int nv = static_cast<int>(m.n_vertices());
  std::vector<double> out(nv, 1.0);
  if (!(length > 0) || nv == 0) return out;
  if (k.confidence.size() != static_cast<size_t>(nv) || k.max_dir_angle.size() != static_cast<size_t>(nv))
    throw InvalidInput("curvature coherence: the curvature has " + std::to_string(k.confidence.size()) +
                       " vertices, the mesh " + std::to_string(nv));
  // The plain heat flow for the confidence, and its connection version
  // (the same weights, each times the edge's transport) for the crosses.
  const HeatFlow flow = heat_flow(m, length, skip_edges);
  const std::vector<double>& mass = flow.mass;
  std::vector<Eigen::Triplet<double>> connection;
  for (auto e : m.edges()) {
    const double w = flow.edge_weight[e.idx()];
    if (w == 0) continue;
    auto h = m.halfedge_handle(e, 0);
    const int a = m.from_vertex_handle(h).idx(), b = m.to_vertex_handle(h).idx();
    const cd r = std::polar(1.0, 4 * ts.transport(h.idx(), m));  // u_b ~ r u_a
    add_block(connection, b, a, -w * r);
    add_block(connection, a, b, -w * std::conj(r));
  }
  Eigen::VectorXd scalar_rhs(nv), cross_rhs(2 * nv);
  for (int v = 0; v < nv; ++v) {
    add_block(connection, v, v, flow.diagonal[v]);
    scalar_rhs[v] = mass[v] * k.confidence[v];
    const cd z = mass[v] * k.confidence[v] * std::polar(1.0, 4 * k.max_dir_angle[v]);
    cross_rhs[2 * v] = z.real();
    cross_rhs[2 * v + 1] = z.imag();
  }
  SparseMatrix c(2 * nv, 2 * nv);
  c.setFromTriplets(connection.begin(), connection.end());
  const Eigen::VectorXd spread = solve_spd(flow.matrix, scalar_rhs, "curvature coherence");
  const Eigen::VectorXd cross = solve_spd(c, cross_rhs, "curvature coherence");
  for (int v = 0; v < nv; ++v) {
    // |z~| <= confidence~ for the continuous heat flow (Kato's inequality);
    // the clamp absorbs the discretization's excess.
    const double z = std::hypot(cross[2 * v], cross[2 * v + 1]);
    out[v] = spread[v] > 0 ? std::min(1.0, z / spread[v]) : 0.0;
  }
  return out;
}

std::vector<FieldSingularity> find_singularities(const TriMesh& m, const TangentSpaces& ts,
                                                 const std::vector<double>& psi) {
  std::vector<FieldSingularity> out;
  for (auto f : m.faces()) {
    double jumps = 0, holonomy = 0;
    for (auto h : m.fh_range(f)) {
      int v = m.from_vertex_handle(h).idx(), w = m.to_vertex_handle(h).idx();
      double rho = ts.transport(h.idx(), m);
      jumps += wrap_angle(4 * psi[w] - 4 * psi[v] - 4 * rho);
      holonomy += rho;
    }
    double index = (jumps + 4 * wrap_angle(holonomy)) / (8 * kPi);
    double q = std::round(index * 4) / 4;
    if (std::abs(q) > 0.125) out.push_back({f.idx(), q});
  }
  return out;
}

CrossField compute_cross_field(const TriMesh& m, const TangentSpaces& ts, const FeatureSet& fs,
                               const CurvatureField& k, const std::vector<DirectionTarget>& strokes,
                               const FieldOptions& opt, StageContext& ctx) {
  const int nv = static_cast<int>(m.n_vertices());
  CrossField cf;
  cf.vertex_angle.assign(nv, 0.0);
  cf.vertex_is_constrained.assign(nv, 0);

  // Hard: feature vertices that are not corners.
  std::vector<int> free_index(nv, -1);
  int n_free = 0;
  std::vector<cd> fixed(nv, 0.0);
  bool have_hard = false;
  for (int v = 0; v < nv; ++v) {
    double tau = fs.vertex_tangent_angle.empty() ? NAN : fs.vertex_tangent_angle[v];
    if (!std::isnan(tau)) {
      fixed[v] = std::polar(1.0, 4 * tau);
      cf.vertex_angle[v] = tau;
      cf.vertex_is_constrained[v] = 1;
      have_hard = true;
    } else if (!m.is_isolated(TriMesh::VertexHandle(v))) {
      free_index[v] = n_free++;
    }
  }
  if (n_free == 0) {
    cf.singularities = find_singularities(m, ts, cf.vertex_angle);
    return cf;
  }

  const auto area = vertex_areas(m);
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * n_free);
  std::vector<double> diag(n_free, 0.0);
  for (auto e : m.edges()) {
    auto h = m.halfedge_handle(e, 0);
    int v = m.from_vertex_handle(h).idx(), w = m.to_vertex_handle(h).idx();
    double wt = std::max(cot_weight(m, e), 1e-6);
    cd r = std::polar(1.0, 4 * ts.transport(h.idx(), m));  // u_w ~ r u_v
    int fv = free_index[v], fw = free_index[w];
    if (fv >= 0) diag[fv] += wt;
    if (fw >= 0) diag[fw] += wt;
    if (fv >= 0 && fw >= 0) {
      add_block(trip, fw, fv, -wt * r);
      add_block(trip, fv, fw, -wt * std::conj(r));
    } else if (fw >= 0) {  // v fixed
      cd b = wt * r * fixed[v];
      rhs[2 * fw] += b.real();
      rhs[2 * fw + 1] += b.imag();
    } else if (fv >= 0) {  // w fixed
      cd b = wt * std::conj(r) * fixed[w];
      rhs[2 * fv] += b.real();
      rhs[2 * fv + 1] += b.imag();
    }
  }
  double max_diag = 0, sum_diag = 0, sum_area = 0;
  for (int v = 0; v < nv; ++v)
    if (free_index[v] >= 0) {
      max_diag = std::max(max_diag, diag[free_index[v]]);
      sum_diag += diag[free_index[v]];
      sum_area += area[v];
    }
  const double mean_stiffness = sum_area > 0 ? sum_diag / sum_area : 1.0;

  // Soft terms: lambda_v |u_v - q_v|^2 on the diagonal and the right side.
  std::vector<double> soft(n_free, 0.0);
  std::vector<cd> soft_rhs(n_free, 0.0);
  bool have_strokes = false;
  for (const auto& s : strokes) {
    if (s.vertex < 0 || s.vertex >= nv) continue;
    cf.vertex_is_constrained[s.vertex] = 1;
    int fv = free_index[s.vertex];
    if (fv < 0) continue;  // features win over strokes
    double w = opt.stroke_weight * max_diag * s.weight;
    soft[fv] += w;
    soft_rhs[fv] += w * std::polar(1.0, 4 * s.angle);
    have_strokes = true;
  }
  double conf_area = 0;
  for (int v = 0; v < nv; ++v)
    if (free_index[v] >= 0) conf_area += area[v] * k.confidence[v];
  const bool have_curvature = sum_area > 0 && conf_area / sum_area >= opt.min_mean_curvature_confidence;
  if (have_curvature) {
    const double chart = std::min(opt.target_mu, opt.target_eta);
    const double lambda = opt.curvature_alignment / (chart * chart);
    for (int v = 0; v < nv; ++v) {
      int fv = free_index[v];
      if (fv < 0) continue;
      double w = lambda * area[v] * k.confidence[v];
      soft[fv] += w;
      soft_rhs[fv] += w * std::polar(1.0, 4 * k.max_dir_angle[v]);
    }
  }
  // A tiny mass shift keeps the system definite where the field has a
  // parallel solution (flat or developable regions without constraints).
  const double eps = 1e-8 * mean_stiffness;
  for (int v = 0; v < nv; ++v) {
    int fv = free_index[v];
    if (fv < 0) continue;
    double d = diag[fv] + soft[fv] + eps * area[v];
    trip.emplace_back(2 * fv, 2 * fv, d);
    trip.emplace_back(2 * fv + 1, 2 * fv + 1, d);
    rhs[2 * fv] += soft_rhs[fv].real();
    rhs[2 * fv + 1] += soft_rhs[fv].imag();
  }
  SparseMatrix a(2 * n_free, 2 * n_free);
  a.setFromTriplets(trip.begin(), trip.end());
  ctx.check_cancelled();

  SparseSolver solver;
  solver.factorize(a, "cross field");
  Eigen::VectorXd u;
  if (have_hard || have_strokes || have_curvature) {
    u = solver.solve(rhs);
  } else {
    // No alignment data: the smoothest field, the smallest eigenvector of
    // (A, M), by inverse iteration from a fixed start.
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    u.resize(2 * n_free);
    for (int i = 0; i < 2 * n_free; ++i) u[i] = g(rng);
    Eigen::VectorXd mass(2 * n_free);
    for (int v = 0; v < nv; ++v)
      if (free_index[v] >= 0) mass[2 * free_index[v]] = mass[2 * free_index[v] + 1] = area[v];
    for (int it = 0; it < opt.smoothest_field_iterations; ++it) {
      ctx.check_cancelled();
      u = solver.solve(Eigen::VectorXd(mass.cwiseProduct(u)));
      double nrm = std::sqrt(u.dot(mass.cwiseProduct(u)));
      if (!(nrm > 0) || !std::isfinite(nrm))
        throw NumericalFailure("fields: the smoothest cross field did not converge");
      u /= nrm;
    }
  }
  for (int v = 0; v < nv; ++v) {
    int fv = free_index[v];
    if (fv < 0) continue;
    cf.vertex_angle[v] = std::atan2(u[2 * fv + 1], u[2 * fv]) / 4;
  }
  cf.singularities = find_singularities(m, ts, cf.vertex_angle);
  return cf;
}

}  // namespace wq
