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
  rhs_.setZero(nv_);
  a_inv_.assign(nv_, Matrix3d::Zero());
  b_.assign(3 * star_.size(), 0.0);
  g_t_.assign(nv_, Vector3d::Zero());
}

double ReducedWaveSystem::energy(const std::vector<Vector4d>& f, double w_norm, double w_rank) const {
  double sum = 0;
  for (int v = 0; v < nv_; ++v) {
    for (int k = row_start_[v]; k < row_start_[v + 1]; ++k) {
      const double r = f[row_target_[k]][0] - row_coeff_[k].dot(f[v]);
      sum += r * r;
    }
    const double n = f[v].squaredNorm() - 1.0;
    const double h = f[v][0] * f[v][3] - f[v][1] * f[v][2];
    sum += w_norm * n * n + w_rank * h * h;
  }
  return sum;
}

void ReducedWaveSystem::assemble(const std::vector<Vector4d>* f, double w_norm, double w_rank,
                                 double lambda, double cc_shift, double t_regularization,
                                 bool with_gradient) {
  double* values = s_.valuePtr();
  std::fill(values, values + s_.nonZeros(), 0.0);
  rhs_.setZero();
  // Constant part of the cc diagonal, for the Marquardt scaling.
  std::vector<double> cc_diag(nv_, 0.0);
  for (int v = 0; v < nv_; ++v)
    for (int k = row_start_[v]; k < row_start_[v + 1]; ++k) {
      cc_diag[row_target_[k]] += 1.0;
      cc_diag[v] += row_coeff_[k][0] * row_coeff_[k][0];
    }
  double mean_diag = 0;
  for (double d : cc_diag) mean_diag += d;
  mean_diag = std::max(mean_diag / std::max(nv_, 1), 1e-300);
  const double floor = 1e-14 * mean_diag;

  Eigen::VectorXd g_cc = Eigen::VectorXd::Zero(nv_);
  Eigen::MatrixXd local, b;
  for (int v = 0; v < nv_; ++v) {
    const int s0 = star_start_[v];
    const int m = star_start_[v + 1] - s0;
    const int nt = nt_[v];
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Vector4d jtr = Vector4d::Zero();
    if (f) {
      const VertexResidual vr = vertex_residual(VertexTerms::NormAndRank, (*f)[v], w_norm, w_rank);
      jtj = vr.J.transpose() * vr.J;
      jtr = vr.J.transpose() * vr.r;
    }
    local.setZero(m, m);
    b.setZero(nt, m);
    Matrix3d a = Matrix3d::Zero();
    Vector3d gt = Vector3d::Zero();
    for (int k = row_start_[v]; k < row_start_[v + 1]; ++k) {
      const Vector4d& c = row_coeff_[k];
      const int j = row_target_[k];
      const int lj = static_cast<int>(std::lower_bound(star_.begin() + s0 + 1, star_.begin() + s0 + m, j) -
                                      (star_.begin() + s0));
      // Row over (cc_j, cc_v, t_v) with coefficients (1, -c0, -c_t).
      local(lj, lj) += 1.0;
      local(0, 0) += c[0] * c[0];
      local(lj, 0) -= c[0];
      local(0, lj) -= c[0];
      double r = 0;
      if (with_gradient) {
        r = (*f)[j][0] - c.dot((*f)[v]);
        g_cc[j] += r;
        g_cc[v] -= c[0] * r;
      }
      for (int p = 0; p < nt; ++p) {
        const double cp = c[t_comp_[v][p]];
        b(p, lj) -= cp;
        b(p, 0) += c[0] * cp;
        if (with_gradient) gt[p] -= cp * r;
        for (int q = 0; q < nt; ++q) a(p, q) += cp * c[t_comp_[v][q]];
      }
    }
    // Vertex terms: the (cc, t) block of J_v^T J_v.
    local(0, 0) += jtj(0, 0);
    if (with_gradient) g_cc[v] += jtr[0];
    for (int p = 0; p < nt; ++p) {
      const int cp = t_comp_[v][p];
      b(p, 0) += jtj(cp, 0);
      if (with_gradient) gt[p] += jtr[cp];
      for (int q = 0; q < nt; ++q) a(p, q) += jtj(cp, t_comp_[v][q]);
    }
    for (int p = 0; p < nt; ++p) a(p, p) += std::max(lambda * a(p, p), floor) + t_regularization;
    // Eliminate t_v: local -= B^T A^{-1} B, rhs += B^T A^{-1} g_t.
    Matrix3d a_inv = Matrix3d::Zero();
    if (nt > 0) {
      Eigen::LLT<Eigen::MatrixXd> llt(a.topLeftCorner(nt, nt));
      if (llt.info() != Eigen::Success)
        throw NumericalFailure("wave: the local (cs, sc, ss) block of vertex " + std::to_string(v) +
                               " is not positive definite");
      a_inv.topLeftCorner(nt, nt) = llt.solve(Eigen::MatrixXd::Identity(nt, nt));
      const Eigen::MatrixXd w = a_inv.topLeftCorner(nt, nt) * b;  // nt x m
      local.noalias() -= b.transpose() * w;
      if (with_gradient) {
        const Eigen::VectorXd ag = a_inv.topLeftCorner(nt, nt) * gt.head(nt);
        const Eigen::VectorXd add = b.transpose() * ag;
        for (int p = 0; p < m; ++p) rhs_[star_[s0 + p]] += add[p];
      }
    }
    a_inv_[v] = a_inv;
    g_t_[v] = gt;
    for (int p = 0; p < nt; ++p)
      for (int q = 0; q < m; ++q) b_[3 * (s0 + q) + p] = b(p, q);
    int k = pair_start_[v];
    for (int p = 0; p < m; ++p)
      for (int q = 0; q <= p; ++q) values[pair_pos_[k++]] += local(p, q);
    cc_diag[v] += jtj(0, 0);
  }
  for (int v = 0; v < nv_; ++v)
    values[diag_pos_[v]] += std::max(lambda * cc_diag[v], lambda > 0 ? floor : 0.0) +
                            cc_shift * problem_->vertex_area[v];
  if (with_gradient) rhs_ -= g_cc;
}

Eigen::VectorXd ReducedWaveSystem::back_substitute(const Eigen::VectorXd& delta_cc) const {
  // delta_t = A^{-1} (-g_t - B delta_cc), per vertex.
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(4 * static_cast<Eigen::Index>(nv_));
  for (int v = 0; v < nv_; ++v) {
    delta[4 * v] = delta_cc[v];
    const int nt = nt_[v];
    if (nt == 0) continue;
    Vector3d rhs = -g_t_[v];
    const int s0 = star_start_[v];
    for (int q = 0; q < star_start_[v + 1] - s0; ++q) {
      const double d = delta_cc[star_[s0 + q]];
      for (int p = 0; p < nt; ++p) rhs[p] -= b_[3 * (s0 + q) + p] * d;
    }
    const Vector3d dt = a_inv_[v] * rhs;
    for (int p = 0; p < nt; ++p) delta[4 * v + t_comp_[v][p]] = dt[p];
  }
  return delta;
}

LmOutcome ReducedWaveSystem::minimize(std::vector<Vector4d>& f, const WaveOptions& options,
                                      StageContext& ctx, double progress_from, double progress_to) {
  LmOutcome out;
  // Eliminated components are exactly 0: they are not unknowns.
  for (int v = 0; v < nv_; ++v) {
    Vector4d kept = Vector4d::Zero();
    kept[0] = f[v][0];
    for (int p = 0; p < nt_[v]; ++p) kept[t_comp_[v][p]] = f[v][t_comp_[v][p]];
    f[v] = kept;
  }
  double e = energy(f, options.w_norm, options.w_rank);
  out.energy.push_back(e);
  if (!analyzed_) {
    solver_.analyze(s_);
    analyzed_ = true;
  }
  double lambda = options.initial_damping;
  std::vector<Vector4d> trial(nv_);
  for (int it = 0; it < options.max_iterations; ++it) {
    ctx.check_cancelled();
    if (e <= options.absolute_energy_tol) {
      out.stop_reason = "energy below absolute tolerance";
      break;
    }
    assemble(&f, options.w_norm, options.w_rank, lambda, 0.0, 0.0, true);
    solver_.factorize(s_, "wave Gauss-Newton step");
    const Eigen::VectorXd delta = back_substitute(solver_.solve(rhs_));
    ++out.iterations;
    for (int v = 0; v < nv_; ++v) trial[v] = f[v] + delta.segment<4>(4 * v);
    const double e_trial = energy(trial, options.w_norm, options.w_rank);
    const double step = delta.lpNorm<Eigen::Infinity>();
    if (std::isfinite(e_trial) && e_trial < e) {
      const double decrease = e - e_trial;
      const double previous = e;
      f.swap(trial);
      e = e_trial;
      out.energy.push_back(e);
      ++out.accepted;
      lambda = std::max(lambda / options.damping_decrease, 1e-15);
      ctx.log().debug("wave: iteration {} E = {:.6e} lambda = {:.1e} step = {:.2e}", it + 1, e, lambda, step);
      ctx.progress(progress_from + (progress_to - progress_from) *
                                       std::min(1.0, (it + 1.0) / options.max_iterations),
                   "iteration " + std::to_string(it + 1) + " E=" + std::to_string(e));
      if (decrease < options.relative_energy_tol * previous) {
        out.stop_reason = "relative energy decrease below tolerance";
        break;
      }
      if (step < options.step_tol) {
        out.stop_reason = "step below tolerance";
        break;
      }
    } else {
      lambda *= options.damping_increase;
      if (step < options.step_tol) {
        out.stop_reason = "step below tolerance";
        break;
      }
      if (lambda > options.max_damping) {
        out.stop_reason = "no decrease at maximal damping";
        break;
      }
    }
  }
  if (out.stop_reason.empty()) out.stop_reason = "iteration limit";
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
  assemble(nullptr, options.w_norm, options.w_rank, 0.0, sigma, 1e-10 * trace / nv_, false);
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
  const Eigen::VectorXd full = back_substitute(x);
  std::vector<Vector4d> f(nv_);
  for (int v = 0; v < nv_; ++v) f[v] = project_rank_one(full.segment<4>(4 * v), nt_[v]);
  return f;
}

}  // namespace wq::wave_detail
