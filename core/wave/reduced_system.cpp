#include "core/wave/reduced_system.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "core/common/errors.h"

namespace wq::wave_detail {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector4d;

ReducedWaveSystem::ReducedWaveSystem(const WaveProblem& problem) : problem_(&problem) {
  nv_ = problem.num_vertices;
  const std::vector<uint8_t> free_bits = wave_free_bits(problem);
  t_comp_.assign(nv_, {0, 0, 0});
  nt_.assign(nv_, 0);
  for (int v = 0; v < nv_; ++v)
    for (int c = 1; c < 4; ++c)
      if ((free_bits[v] >> c) & 1) t_comp_[v][nt_[v]++] = c;

  // Directed rows grouped by source: r = cc_target - c~ . f_source.
  const EdgeRows rows = wave_rows(problem);
  row_start_.assign(nv_ + 1, 0);
  for (const WaveEdge& e : problem.edges) {
    ++row_start_[e.v0 + 1];
    ++row_start_[e.v1 + 1];
  }
  for (int v = 0; v < nv_; ++v) row_start_[v + 1] += row_start_[v];
  row_target_.resize(row_start_[nv_]);
  row_coeff_.resize(row_start_[nv_]);
  std::vector<int> fill(row_start_.begin(), row_start_.end() - 1);
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    const WaveEdge& ed = problem.edges[e];
    const auto& r0 = rows.coeff[2 * e];      // -c~ on v0, e1 on v1
    const auto& r1 = rows.coeff[2 * e + 1];  // e1 on v0, -c~ on v1
    int k = fill[ed.v0]++;
    row_target_[k] = ed.v1;
    row_coeff_[k] = -Vector4d(r0[0], r0[1], r0[2], r0[3]);
    k = fill[ed.v1]++;
    row_target_[k] = ed.v0;
    row_coeff_[k] = -Vector4d(r1[4], r1[5], r1[6], r1[7]);
  }

  // Closed stars: self, then the distinct targets in increasing order.
  star_start_.assign(nv_ + 1, 0);
  star_.clear();
  star_.reserve(row_start_[nv_] + nv_);
  for (int v = 0; v < nv_; ++v) {
    star_.push_back(v);
    std::vector<int> t(row_target_.begin() + row_start_[v], row_target_.begin() + row_start_[v + 1]);
    std::sort(t.begin(), t.end());
    t.erase(std::unique(t.begin(), t.end()), t.end());
    star_.insert(star_.end(), t.begin(), t.end());
    star_start_[v + 1] = static_cast<int>(star_.size());
  }

  // Pattern of S: every pair inside a star, lower triangle.
  std::vector<uint64_t> keys;
  size_t pair_count = 0;
  for (int v = 0; v < nv_; ++v) {
    const size_t m = star_start_[v + 1] - star_start_[v];
    pair_count += m * (m + 1) / 2;
  }
  keys.reserve(pair_count);
  auto key = [](int a, int b) {
    const int row = std::max(a, b), col = std::min(a, b);
    return (static_cast<uint64_t>(col) << 32) | static_cast<uint32_t>(row);
  };
  for (int v = 0; v < nv_; ++v)
    for (int p = star_start_[v]; p < star_start_[v + 1]; ++p)
      for (int q = star_start_[v]; q <= p; ++q) keys.push_back(key(star_[p], star_[q]));
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  s_.resize(nv_, nv_);
  s_.resizeNonZeros(static_cast<Eigen::Index>(keys.size()));
  int* outer = s_.outerIndexPtr();
  int* inner = s_.innerIndexPtr();
  std::fill(outer, outer + nv_ + 1, 0);
  for (size_t k = 0; k < keys.size(); ++k) {
    ++outer[(keys[k] >> 32) + 1];
    inner[k] = static_cast<int>(keys[k] & 0xffffffffu);
  }
  for (int c = 0; c < nv_; ++c) outer[c + 1] += outer[c];
  auto position = [&](int a, int b) {
    const int row = std::max(a, b), col = std::min(a, b);
    const int* begin = inner + outer[col];
    const int* end = inner + outer[col + 1];
    return static_cast<int>(std::lower_bound(begin, end, row) - inner);
  };
  pair_start_.assign(nv_ + 1, 0);
  pair_pos_.clear();
  pair_pos_.reserve(pair_count);
  for (int v = 0; v < nv_; ++v) {
    for (int p = star_start_[v]; p < star_start_[v + 1]; ++p)
      for (int q = star_start_[v]; q <= p; ++q) pair_pos_.push_back(position(star_[p], star_[q]));
    pair_start_[v + 1] = static_cast<int>(pair_pos_.size());
  }
  diag_pos_.resize(nv_);
  for (int v = 0; v < nv_; ++v) diag_pos_[v] = position(v, v);

  // The edge rows' part of everything, once. A row over (cc_j, cc_v, t_v)
  // has coefficients (1, -c0, -c_t).
  row_local_.resize(row_target_.size());
  row_t_.resize(row_target_.size());
  edge_values_.assign(keys.size(), 0.0);
  edge_cc_diag_.assign(nv_, 0.0);
  edge_a_.assign(nv_, Matrix3d::Zero());
  b_.assign(3 * star_.size(), 0.0);
  for (int v = 0; v < nv_; ++v) {
    const int s0 = star_start_[v];
    const int m = star_start_[v + 1] - s0;
    max_star_ = std::max(max_star_, m);
    const int* pairs = pair_pos_.data() + pair_start_[v];
    for (int k = row_start_[v]; k < row_start_[v + 1]; ++k) {
      const Vector4d& c = row_coeff_[k];
      const int lj = static_cast<int>(
          std::lower_bound(star_.begin() + s0 + 1, star_.begin() + s0 + m, row_target_[k]) -
          (star_.begin() + s0));
      row_local_[k] = lj;
      Vector3d ct = Vector3d::Zero();
      for (int p = 0; p < nt_[v]; ++p) ct[p] = c[t_comp_[v][p]];
      row_t_[k] = ct;
      const int tri = lj * (lj + 1) / 2;  // pair (lj, 0); (lj, lj) is tri + lj
      edge_values_[pairs[tri + lj]] += 1.0;
      edge_values_[pairs[0]] += c[0] * c[0];
      edge_values_[pairs[tri]] -= c[0];
      edge_cc_diag_[row_target_[k]] += 1.0;
      edge_cc_diag_[v] += c[0] * c[0];
      edge_a_[v] += ct * ct.transpose();
      for (int p = 0; p < 3; ++p) {
        b_[3 * (s0 + lj) + p] -= ct[p];
        b_[3 * s0 + p] += c[0] * ct[p];
      }
    }
  }
  double mean_diag = 0;
  for (double d : edge_cc_diag_) mean_diag += d;
  mean_diag = std::max(mean_diag / std::max(nv_, 1), 1e-300);
  floor_ = 1e-14 * mean_diag;

  rhs_.setZero(nv_);
  g_cc_.setZero(nv_);
  a_inv_.assign(nv_, Matrix3d::Zero());
  b_self_.assign(nv_, Vector3d::Zero());
  g_t_.assign(nv_, Vector3d::Zero());
  vertex_cc_diag_.assign(nv_, 0.0);
  w_.assign(max_star_, Vector3d::Zero());
}

double ReducedWaveSystem::energy(const std::vector<Vector4d>& f, double w_norm, double w_rank,
                                 double w_norm_corner) const {
  double sum = 0;
  for (int v = 0; v < nv_; ++v) {
    for (int k = row_start_[v]; k < row_start_[v + 1]; ++k) {
      const double r = f[row_target_[k]][0] - row_coeff_[k].dot(f[v]);
      sum += r * r;
    }
    const double n = f[v].squaredNorm() - 1.0;
    const double h = f[v][0] * f[v][3] - f[v][1] * f[v][2];
    sum += (problem_->kind[v] == WaveVertexKind::Corner ? w_norm_corner : w_norm) * n * n + w_rank * h * h;
  }
  return sum;
}

void ReducedWaveSystem::assemble(const std::vector<Vector4d>* f, double w_norm, double w_rank,
                                 double w_norm_corner, double lambda, double cc_shift, double t_regularization,
                                 bool with_gradient) {
  double* values = s_.valuePtr();
  std::copy(edge_values_.begin(), edge_values_.end(), values);
  rhs_.setZero();
  g_cc_.setZero();
  for (int v = 0; v < nv_; ++v) {
    const int s0 = star_start_[v];
    const int m = star_start_[v + 1] - s0;
    const int nt = nt_[v];
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Vector4d jtr = Vector4d::Zero();
    if (f) {
      const double wn = problem_->kind[v] == WaveVertexKind::Corner ? w_norm_corner : w_norm;
      const VertexResidual vr = vertex_residual(VertexTerms::NormAndRank, (*f)[v], wn, w_rank);
      jtj.noalias() = vr.J.transpose() * vr.J;
      jtr.noalias() = vr.J.transpose() * vr.r;
    }
    Vector3d gt = Vector3d::Zero();
    if (with_gradient) {
      const Vector4d& fv = (*f)[v];
      for (int k = row_start_[v]; k < row_start_[v + 1]; ++k) {
        const int j = row_target_[k];
        const double r = (*f)[j][0] - row_coeff_[k].dot(fv);
        g_cc_[j] += r;
        g_cc_[v] -= row_coeff_[k][0] * r;
        gt -= row_t_[k] * r;
      }
      g_cc_[v] += jtr[0];
    }
    // Vertex terms: the (cc, t) block of J_v^T J_v.
    values[pair_pos_[pair_start_[v]]] += jtj(0, 0);
    vertex_cc_diag_[v] = jtj(0, 0);
    if (nt == 0) {
      g_t_[v] = gt;
      continue;
    }
    Matrix3d a = edge_a_[v];
    Vector3d b0 = Eigen::Map<const Vector3d>(&b_[3 * s0]);
    for (int p = 0; p < nt; ++p) {
      const int cp = t_comp_[v][p];
      b0[p] += jtj(cp, 0);
      if (with_gradient) gt[p] += jtr[cp];
      for (int q = 0; q < nt; ++q) a(p, q) += jtj(cp, t_comp_[v][q]);
    }
    for (int p = 0; p < nt; ++p) a(p, p) += std::max(lambda * a(p, p), floor_) + t_regularization;
    for (int p = nt; p < 3; ++p) a(p, p) = 1.0;  // padding: B's rows there are 0
    // Eliminate t_v: S -= B^T A^{-1} B, rhs += B^T A^{-1} g_t.
    const Eigen::LLT<Matrix3d> llt(a);
    if (llt.info() != Eigen::Success)
      throw NumericalFailure("wave: the local (cs, sc, ss) block of vertex " + std::to_string(v) +
                             " is not positive definite");
    Matrix3d a_inv = llt.solve(Matrix3d::Identity());
    for (int p = nt; p < 3; ++p) a_inv.row(p).setZero(), a_inv.col(p).setZero();
    auto column = [&](int q) -> Vector3d {
      return q == 0 ? b0 : Vector3d(Eigen::Map<const Vector3d>(&b_[3 * (s0 + q)]));
    };
    for (int q = 0; q < m; ++q) w_[q].noalias() = a_inv * column(q);
    int k = pair_start_[v];
    for (int p = 0; p < m; ++p) {
      const Vector3d bp = column(p);
      for (int q = 0; q <= p; ++q) values[pair_pos_[k++]] -= bp.dot(w_[q]);
    }
    if (with_gradient) {
      const Vector3d ag = a_inv * gt;
      for (int p = 0; p < m; ++p) rhs_[star_[s0 + p]] += column(p).dot(ag);
    }
    a_inv_[v] = a_inv;
    b_self_[v] = b0;
    g_t_[v] = gt;
  }
  for (int v = 0; v < nv_; ++v)
    values[diag_pos_[v]] += std::max(lambda * (edge_cc_diag_[v] + vertex_cc_diag_[v]),
                                     lambda > 0 ? floor_ : 0.0) +
                            cc_shift * problem_->vertex_area[v];
  if (with_gradient) rhs_ -= g_cc_;
}

void ReducedWaveSystem::back_substitute(const Eigen::VectorXd& delta_cc,
                                        Eigen::VectorXd& delta) const {
  // delta_t = A^{-1} (-g_t - B delta_cc), per vertex.
  delta.setZero(4 * static_cast<Eigen::Index>(nv_));
  for (int v = 0; v < nv_; ++v) {
    delta[4 * v] = delta_cc[v];
    const int nt = nt_[v];
    if (nt == 0) continue;
    const int s0 = star_start_[v];
    Vector3d rhs = -g_t_[v] - b_self_[v] * delta_cc[v];
    for (int q = 1; q < star_start_[v + 1] - s0; ++q)
      rhs -= Eigen::Map<const Vector3d>(&b_[3 * (s0 + q)]) * delta_cc[star_[s0 + q]];
    const Vector3d dt = a_inv_[v] * rhs;
    for (int p = 0; p < nt; ++p) delta[4 * v + t_comp_[v][p]] = dt[p];
  }
}

LmOutcome ReducedWaveSystem::minimize(std::vector<Vector4d>& f, const WaveOptions& options,
                                      StageContext& ctx, double progress_from, double progress_to) {
  // Eliminated components are exactly 0: they are not unknowns.
  for (int v = 0; v < nv_; ++v) {
    Vector4d kept = Vector4d::Zero();
    kept[0] = f[v][0];
    for (int p = 0; p < nt_[v]; ++p) kept[t_comp_[v][p]] = f[v][t_comp_[v][p]];
    f[v] = kept;
  }
  if (!analyzed_) {
    solver_.analyze(s_);
    analyzed_ = true;
  }
  Eigen::VectorXd delta_cc(nv_);
  const double w_norm_corner = options.w_norm * options.corner_norm_weight;
  auto energy_of = [&](const std::vector<Vector4d>& g) {
    return energy(g, options.w_norm, options.w_rank, w_norm_corner);
  };
  // Every step reassembles: lambda enters A_tt, so S changes even when f
  // does not.
  int factorizations = 0;
  bool have_factor = false;  // the solver holds the factor of an earlier step's S
  Eigen::VectorXd r(nv_), z(nv_), p(nv_), sp(nv_);
  // Conjugate gradients on S x = rhs_ preconditioned by the held factor;
  // false when it does not reach the tolerance within the budget.
  auto reuse_factor = [&](Eigen::VectorXd& x) {
    const double target = options.reuse_cg_tolerance * rhs_.norm();
    x.setZero();
    r = rhs_;
    z = solver_.solve(r);
    p = z;
    double rz = r.dot(z);
    for (int k = 0; k < options.reuse_cg_iterations; ++k) {
      sp.noalias() = s_.selfadjointView<Eigen::Lower>() * p;
      const double curvature = p.dot(sp);
      if (!(curvature > 0)) return false;
      const double a = rz / curvature;
      x += a * p;
      r -= a * sp;
      if (r.norm() <= target) return true;
      z = solver_.solve(r);
      const double rz_next = r.dot(z);
      p = z + (rz_next / rz) * p;
      rz = rz_next;
    }
    return false;
  };
  auto step_at = [&](const std::vector<Vector4d>& fv, double lambda, bool, Eigen::VectorXd& delta) {
    assemble(&fv, options.w_norm, options.w_rank, w_norm_corner, lambda, 0.0, 0.0, true);
    if (!(options.reuse_cg_iterations > 0 && have_factor && reuse_factor(delta_cc))) {
      solver_.factorize(s_, "wave Gauss-Newton step");
      have_factor = true;
      ++factorizations;
      delta_cc = solver_.solve(rhs_);
    }
    back_substitute(delta_cc, delta);
  };
  std::vector<double> cc(nv_);
  auto extrema_of = [&](const std::vector<Vector4d>& g, std::vector<int>& out) {
    for (int v = 0; v < nv_; ++v) cc[v] = g[v][0];
    return pl_extrema(*problem_, cc, out);
  };
  LmOutcome out = run_lm(f, options, ctx, progress_from, progress_to, energy_of, step_at, extrema_of);
  out.factorizations = factorizations;
  return out;
}

namespace {

// The nearest unit rank-1 f = u (x) v to (cc, t) meeting the vertex's
// constraints: none, ss = 0 (u or v axis-aligned), or cs = sc = ss = 0.
Vector4d project_rank_one(const Vector4d& g, int nt) {
  if (nt == 0) return Vector4d(g[0] < 0 ? -1.0 : 1.0, 0, 0, 0);
  if (nt < 3) {
    const Eigen::Vector2d along_phi(g[0], g[1]), along_theta(g[0], g[2]);
    if (along_phi.norm() == 0 && along_theta.norm() == 0) return Vector4d(1, 0, 0, 0);
    if (along_phi.norm() >= along_theta.norm()) {
      const Eigen::Vector2d u = along_phi.normalized();
      return Vector4d(u[0], u[1], 0, 0);
    }
    const Eigen::Vector2d u = along_theta.normalized();
    return Vector4d(u[0], 0, u[1], 0);
  }
  Eigen::Matrix2d m;
  m << g[0], g[1], g[2], g[3];
  if (m.norm() == 0) return Vector4d(1, 0, 0, 0);
  Eigen::JacobiSVD<Eigen::Matrix2d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector2d u = svd.matrixU().col(0), v = svd.matrixV().col(0);
  Vector4d f(u[0] * v[0], u[0] * v[1], u[1] * v[0], u[1] * v[1]);
  if (f.dot(g) < 0) f = -f;
  return f;
}

}  // namespace

std::vector<Vector4d> ReducedWaveSystem::initialize(const WaveOptions& options, StageContext& ctx,
                                                    int& iterations, double progress_from,
                                                    double progress_to) {
  double trace = 0, area = 0;
  for (int v = 0; v < nv_; ++v) {
    for (int k = row_start_[v]; k < row_start_[v + 1]; ++k) trace += 1.0 + row_coeff_[k][0] * row_coeff_[k][0];
    area += problem_->vertex_area[v];
  }
  const double sigma = options.init_shift * trace / area;
  assemble(nullptr, options.w_norm, options.w_rank, options.w_norm, 0.0, sigma, 1e-10 * trace / nv_, false);
  if (!analyzed_) {
    solver_.analyze(s_);
    analyzed_ = true;
  }
  solver_.factorize(s_, "wave initialization");

  const Eigen::Map<const Eigen::VectorXd> mass(problem_->vertex_area.data(), nv_);
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> uni(0.5, 1.5);
  Eigen::VectorXd x(nv_);
  for (int v = 0; v < nv_; ++v) x[v] = uni(rng);  // cc is gauge-invariant: so is this start
  auto m_norm = [&](const Eigen::VectorXd& y) { return std::sqrt(y.dot(mass.cwiseProduct(y))); };
  x /= m_norm(x);
  auto quotient = [&](const Eigen::VectorXd& y) {
    return y.dot(s_.selfadjointView<Eigen::Lower>() * y) / y.dot(mass.cwiseProduct(y));
  };
  double q = quotient(x);
  iterations = 0;
  while (iterations < options.init_inverse_iterations) {
    ctx.check_cancelled();
    Eigen::VectorXd y = solver_.solve(Eigen::VectorXd(mass.cwiseProduct(x)));
    const double n = m_norm(y);
    if (!(n > 0) || !std::isfinite(n))
      throw NumericalFailure("wave initialization: inverse iteration lost the vector");
    x = y / n;
    ++iterations;
    ctx.progress(progress_from + (progress_to - progress_from) * iterations /
                                     std::max(1, options.init_inverse_iterations),
                 "initialization, inverse iteration " + std::to_string(iterations));
    const double next = quotient(x);
    const bool converged = std::abs(q - next) <= options.init_eigen_tol * std::abs(next);
    q = next;
    if (converged) break;
  }
  // t = -A^{-1} B cc (g_t is zero after a gradient-free assembly).
  Eigen::VectorXd full;
  back_substitute(x, full);
  std::vector<Vector4d> f(nv_);
  for (int v = 0; v < nv_; ++v) f[v] = project_rank_one(full.segment<4>(4 * v), nt_[v]);
  return f;
}

}  // namespace wq::wave_detail
