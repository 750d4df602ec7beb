#include "core/wave/block_system.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/SparseCore>

#include "core/common/errors.h"

namespace wq::wave_detail {

namespace {

using Eigen::Matrix4d;
using Eigen::Vector4d;

int mod4(int k) { return ((k % 4) + 4) % 4; }

// f^e = P_kappa f^v for X_v = R90^kappa X[e] (ALGORITHM.md §0).
Matrix4d wave_permutation(int kappa) {
  Matrix4d p = Matrix4d::Zero();
  switch (mod4(kappa)) {
    case 0: p.setIdentity(); break;
    case 1: p(0, 0) = 1; p(1, 2) = 1; p(2, 1) = -1; p(3, 3) = -1; break;
    case 2: p(0, 0) = 1; p(1, 1) = -1; p(2, 2) = -1; p(3, 3) = 1; break;
    case 3: p(0, 0) = 1; p(1, 2) = -1; p(2, 1) = 1; p(3, 3) = -1; break;
  }
  return p;
}

// g^e = Q_kappa g^v for g = (cos theta, sin theta, cos phi, sin phi).
Matrix4d pgp_permutation(int kappa) {
  Matrix4d q = Matrix4d::Zero();
  switch (mod4(kappa)) {
    case 0: q.setIdentity(); break;
    case 1: q(0, 2) = 1; q(1, 3) = -1; q(2, 0) = 1; q(3, 1) = 1; break;
    case 2: q(0, 0) = 1; q(1, 1) = -1; q(2, 2) = 1; q(3, 3) = -1; break;
    case 3: q(0, 2) = 1; q(1, 3) = 1; q(2, 0) = 1; q(3, 1) = -1; break;
  }
  return q;
}

// Eq. 16: cc_j = c_ij . f_i in the edge frame.
Vector4d propagation(double alpha, double beta) {
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  const double cb = std::cos(beta), sb = std::sin(beta);
  return {ca * cb, -ca * sb, -sa * cb, sa * sb};
}

}  // namespace

EdgeRows wave_rows(const WaveProblem& problem) {
  EdgeRows rows;
  rows.per_edge = 2;
  rows.coeff.resize(2 * problem.edges.size());
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    const WaveEdge& ed = problem.edges[e];
    // r_ij = f_j[0] - c_ij^T P_{kappa(i,e)} f_i, and the same from j to i.
    const Vector4d a = -(wave_permutation(ed.k0).transpose() * propagation(ed.alpha, ed.beta));
    const Vector4d b = -(wave_permutation(ed.k1).transpose() * propagation(-ed.alpha, -ed.beta));
    auto& r0 = rows.coeff[2 * e];
    auto& r1 = rows.coeff[2 * e + 1];
    for (int c = 0; c < 4; ++c) {
      r0[c] = a[c];
      r0[4 + c] = c == 0 ? 1.0 : 0.0;
      r1[c] = c == 0 ? 1.0 : 0.0;
      r1[4 + c] = b[c];
    }
  }
  return rows;
}

EdgeRows pgp_rows(const WaveProblem& problem) {
  EdgeRows rows;
  rows.per_edge = 4;
  rows.coeff.resize(4 * problem.edges.size());
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    const WaveEdge& ed = problem.edges[e];
    // R(alpha) [Q g_i]_{12} - [Q g_j]_{12} and R(beta) [Q g_i]_{34} - [Q g_j]_{34}.
    Matrix4d rot = Matrix4d::Zero();
    rot.block<2, 2>(0, 0) << std::cos(ed.alpha), -std::sin(ed.alpha), std::sin(ed.alpha),
        std::cos(ed.alpha);
    rot.block<2, 2>(2, 2) << std::cos(ed.beta), -std::sin(ed.beta), std::sin(ed.beta),
        std::cos(ed.beta);
    const Matrix4d a = rot * pgp_permutation(ed.k0);
    const Matrix4d b = -pgp_permutation(ed.k1);
    for (int r = 0; r < 4; ++r) {
      auto& row = rows.coeff[4 * e + r];
      for (int c = 0; c < 4; ++c) {
        row[c] = a(r, c);
        row[4 + c] = b(r, c);
      }
    }
  }
  return rows;
}

std::vector<uint8_t> wave_free_bits(const WaveProblem& problem) {
  std::vector<uint8_t> bits(problem.num_vertices, 0xF);
  for (int v = 0; v < problem.num_vertices; ++v) {
    switch (problem.kind[v]) {
      case WaveVertexKind::Free: break;
      case WaveVertexKind::FeatureAlongX:
      case WaveVertexKind::FeatureAlongY:
      case WaveVertexKind::FeatureMixed: bits[v] = 0x7; break;  // eq. 20: ss = 0
      case WaveVertexKind::Corner: bits[v] = 0x1; break;        // eq. 21: cs = sc = ss = 0
    }
  }
  return bits;
}

std::vector<uint8_t> pgp_free_bits(const WaveProblem& problem) {
  std::vector<uint8_t> bits(problem.num_vertices, 0xF);
  for (int v = 0; v < problem.num_vertices; ++v) {
    switch (problem.kind[v]) {
      case WaveVertexKind::Free: break;
      case WaveVertexKind::FeatureAlongX: bits[v] = 0x7; break;  // sin phi = 0
      case WaveVertexKind::FeatureAlongY: bits[v] = 0xD; break;  // sin theta = 0
      case WaveVertexKind::FeatureMixed:
      case WaveVertexKind::Corner: bits[v] = 0x5; break;  // both
    }
  }
  return bits;
}

BlockSystem::BlockSystem(const WaveProblem& problem, EdgeRows rows, std::vector<uint8_t> free_bits)
    : problem_(&problem), rows_(std::move(rows)), free_bits_(std::move(free_bits)) {
  const int nv = problem.num_vertices;
  column_.assign(4 * static_cast<size_t>(nv), -1);
  for (int v = 0; v < nv; ++v)
    for (int c = 0; c < 4; ++c)
      if (is_free(v, c)) column_[4 * v + c] = num_free_++;

  // Blocks of K_E: one per vertex (diagonal) and one per vertex pair.
  std::vector<Matrix4d> diag(nv, Matrix4d::Zero());
  struct Pair {
    int lo, hi;
    Matrix4d k_hi_lo;  // rows: components of hi, columns: components of lo
  };
  std::vector<Pair> pairs;
  pairs.reserve(problem.edges.size());
  const int per = rows_.per_edge;
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    const WaveEdge& ed = problem.edges[e];
    Matrix4d k01 = Matrix4d::Zero();  // rows v0, columns v1
    for (int r = 0; r < per; ++r) {
      const auto& co = rows_.coeff[e * per + r];
      const Vector4d a(co[0], co[1], co[2], co[3]);
      const Vector4d b(co[4], co[5], co[6], co[7]);
      diag[ed.v0] += a * a.transpose();
      diag[ed.v1] += b * b.transpose();
      k01 += a * b.transpose();
    }
    if (ed.v0 < ed.v1)
      pairs.push_back({ed.v0, ed.v1, k01.transpose()});
    else
      pairs.push_back({ed.v1, ed.v0, k01});
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& x, const Pair& y) { return x.lo != y.lo ? x.lo < y.lo : x.hi < y.hi; });
  // Merge repeated vertex pairs (possible on tiny periodic meshes).
  size_t out = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (out > 0 && pairs[out - 1].lo == pairs[i].lo && pairs[out - 1].hi == pairs[i].hi)
      pairs[out - 1].k_hi_lo += pairs[i].k_hi_lo;
    else
      pairs[out++] = pairs[i];
  }
  pairs.resize(out);

  // Compressed lower triangle, column by column: own block first, then the
  // blocks of higher neighbours in increasing order (rows stay sorted).
  std::vector<int> outer(num_free_ + 1, 0);
  std::vector<int> inner;
  std::vector<double> values;
  size_t p = 0;
  int col = 0;
  for (int v = 0; v < nv; ++v) {
    const size_t pair_begin = p;
    while (p < pairs.size() && pairs[p].lo == v) ++p;
    for (int c = 0; c < 4; ++c) {
      if (!is_free(v, c)) continue;
      for (int r = c; r < 4; ++r) {
        if (!is_free(v, r)) continue;
        inner.push_back(column(v, r));
        values.push_back(diag[v](r, c));
      }
      for (size_t q = pair_begin; q < p; ++q) {
        const int w = pairs[q].hi;
        for (int r = 0; r < 4; ++r) {
          if (!is_free(w, r)) continue;
          inner.push_back(column(w, r));
          values.push_back(pairs[q].k_hi_lo(r, c));
        }
      }
      outer[++col] = static_cast<int>(inner.size());
    }
  }
  k_edge_.resize(num_free_, num_free_);
  k_edge_.reserve(static_cast<Eigen::Index>(values.size()));
  k_edge_.resizeNonZeros(static_cast<Eigen::Index>(values.size()));
  std::copy(outer.begin(), outer.end(), k_edge_.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), k_edge_.innerIndexPtr());
  std::copy(values.begin(), values.end(), k_edge_.valuePtr());
}

int BlockSystem::diagonal_entry(int v, int r, int c) const {
  // Column (v,c) starts with rows (v,c), (v,c+1), ... over the free ones.
  int offset = 0;
  for (int q = c; q < r; ++q)
    if (is_free(v, q)) ++offset;
  return k_edge_.outerIndexPtr()[column(v, c)] + offset;
}

Eigen::VectorXd BlockSystem::gather(const std::vector<Vector4d>& f) const {
  Eigen::VectorXd x(num_free_);
  for (int v = 0; v < problem_->num_vertices; ++v)
    for (int c = 0; c < 4; ++c)
      if (column(v, c) >= 0) x[column(v, c)] = f[v][c];
  return x;
}

void BlockSystem::scatter(const Eigen::VectorXd& x, std::vector<Vector4d>& f) const {
  f.resize(problem_->num_vertices);
  for (int v = 0; v < problem_->num_vertices; ++v)
    for (int c = 0; c < 4; ++c) f[v][c] = column(v, c) >= 0 ? x[column(v, c)] : 0.0;
}

double BlockSystem::edge_energy(const std::vector<Vector4d>& f) const {
  // From the rows, not from x^T K x: exact solutions need E down to 1e-20.
  double sum = 0;
  const int per = rows_.per_edge;
  for (size_t e = 0; e < problem_->edges.size(); ++e) {
    const Vector4d& fi = f[problem_->edges[e].v0];
    const Vector4d& fj = f[problem_->edges[e].v1];
    for (int r = 0; r < per; ++r) {
      const auto& co = rows_.coeff[e * per + r];
      const double res = co[0] * fi[0] + co[1] * fi[1] + co[2] * fi[2] + co[3] * fi[3] +
                         co[4] * fj[0] + co[5] * fj[1] + co[6] * fj[2] + co[7] * fj[3];
      sum += res * res;
    }
  }
  return sum;
}

VertexResidual vertex_residual(VertexTerms terms, const Vector4d& f, double w_a, double w_b) {
  VertexResidual out;
  const double sa = std::sqrt(w_a), sb = std::sqrt(w_b);
  if (terms == VertexTerms::NormAndRank) {
    out.r << sa * (f.squaredNorm() - 1.0), sb * (f[0] * f[3] - f[1] * f[2]);
    out.J.row(0) = 2.0 * sa * f.transpose();
    // Gradient of f^T H f is (H + H^T) f (erratum 5).
    out.J.row(1) << sb * f[3], -sb * f[2], -sb * f[1], sb * f[0];
  } else {
    out.r << sa * (f[0] * f[0] + f[1] * f[1] - 1.0), sb * (f[2] * f[2] + f[3] * f[3] - 1.0);
    out.J.row(0) << 2 * sa * f[0], 2 * sa * f[1], 0, 0;
    out.J.row(1) << 0, 0, 2 * sb * f[2], 2 * sb * f[3];
  }
  return out;
}

double vertex_energy(VertexTerms terms, const std::vector<Vector4d>& f, double w_a, double w_b) {
  double sum = 0;
  for (const Vector4d& fv : f) sum += vertex_residual(terms, fv, w_a, w_b).r.squaredNorm();
  return sum;
}

LmOutcome run_lm(std::vector<Vector4d>& f, const WaveOptions& options, StageContext& ctx,
                 double progress_from, double progress_to, const LmEnergy& energy_of,
                 const LmStep& step_at, const LmExtrema& extrema_of) {
  LmOutcome out;
  const bool track_structure = options.structure_window > 0 && extrema_of;
  std::vector<int> extrema, previous_extrema;
  int settled_steps = 0;  // accepted steps since the extrema last changed
  if (track_structure) extrema_of(f, previous_extrema);
  const size_t nv = f.size();
  double energy = energy_of(f);
  out.energy.push_back(energy);
  double lambda = options.initial_damping;
  double increase = options.damping_increase;  // grows over rejections in a row
  std::vector<Vector4d> trial(nv);
  Eigen::VectorXd delta(4 * static_cast<Eigen::Index>(nv));
  bool relinearize = true;
  for (int it = 0; it < options.max_iterations; ++it) {
    ctx.check_cancelled();
    if (energy <= options.absolute_energy_tol) {
      out.stop_reason = "energy below absolute tolerance";
      break;
    }
    step_at(f, lambda, relinearize, delta);
    ++out.iterations;
    for (size_t v = 0; v < nv; ++v) trial[v] = f[v] + delta.segment<4>(4 * v);
    double trial_energy = energy_of(trial);
    double step = delta.lpNorm<Eigen::Infinity>();
    const double full_step = step;
    bool shortened = false;
    // Backtracking: the direction is usually good where the full step
    // overshoots; halving it costs an energy evaluation, not a factorization.
    for (int b = 0; b < options.backtracking_steps &&
                    !(std::isfinite(trial_energy) && trial_energy < energy);
         ++b) {
      delta *= 0.5;
      step *= 0.5;
      for (size_t v = 0; v < nv; ++v) trial[v] = f[v] + delta.segment<4>(4 * v);
      trial_energy = energy_of(trial);
      shortened = true;
    }
    if (std::isfinite(trial_energy) && trial_energy < energy) {
      const double decrease = energy - trial_energy;
      const double previous = energy;
      f.swap(trial);
      energy = trial_energy;
      out.energy.push_back(energy);
      ++out.accepted;
      // A shortened step says the model overreached: damp more next time
      // instead of less.
      lambda = shortened ? lambda * options.damping_increase
                         : std::max(lambda / options.damping_decrease, 1e-15);
      relinearize = true;
      increase = options.damping_increase;
      ctx.log().debug("wave: iteration {} E = {:.6e} lambda = {:.1e} step = {:.2e}", it + 1, energy,
                      lambda, step);
      ctx.progress(progress_from + (progress_to - progress_from) *
                                       std::min(1.0, (it + 1.0) / options.max_iterations),
                   "iteration " + std::to_string(it + 1) + " E=" + std::to_string(energy));
      if (decrease < options.relative_energy_tol * previous) {
        out.stop_reason = "relative energy decrease below tolerance";
        break;
      }
      if (step < options.step_tol) {
        out.stop_reason = "step below tolerance";
        break;
      }
      // Stall: over the last stall_window accepted steps E fell by less than
      // stall_tolerance relative; the wave's structure no longer changes.
      const int w = options.stall_window;
      if (w > 0 && out.accepted >= w) {
        const double before = out.energy[out.energy.size() - 1 - w];
        if (before - energy < options.stall_tolerance * before) {
          out.stop_reason = "energy stalled";
          break;
        }
      }
      if (track_structure) {
        const double amplitude = extrema_of(f, extrema);
        settled_steps = extrema == previous_extrema ? settled_steps + 1 : 0;
        extrema.swap(previous_extrema);
        if (settled_steps >= options.structure_window &&
            amplitude >= options.structure_min_amplitude) {
          out.stop_reason = "wave structure settled";
          break;
        }
      }
    } else {
      lambda *= increase;
      increase *= options.damping_increase_growth;
      relinearize = false;
      if (full_step < options.step_tol) {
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

double pl_extrema(const WaveProblem& problem, const std::vector<double>& value, std::vector<int>& out) {
  const int nv = problem.num_vertices;
  // +1 above every neighbour so far, -1 below, 0 neither; 2 = unvisited.
  std::vector<int8_t> kind(nv, 2);
  auto above = [&](int a, int b) { return value[a] > value[b] || (value[a] == value[b] && a > b); };
  for (const WaveEdge& e : problem.edges) {
    const bool up = above(e.v0, e.v1);
    int8_t& k0 = kind[e.v0];
    int8_t& k1 = kind[e.v1];
    k0 = k0 == 2 ? (up ? 1 : -1) : (k0 == (up ? 1 : -1) ? k0 : 0);
    k1 = k1 == 2 ? (up ? -1 : 1) : (k1 == (up ? -1 : 1) ? k1 : 0);
  }
  out.clear();
  double amplitude = std::numeric_limits<double>::infinity();
  for (int v = 0; v < nv; ++v) {
    if (kind[v] != 1 && kind[v] != -1) continue;
    out.push_back(kind[v] * (v + 1));
    amplitude = std::min(amplitude, std::abs(value[v]));
  }
  return amplitude;
}

LmOutcome minimize_lm(const BlockSystem& system, VertexTerms terms, double w_a, double w_b,
                      std::vector<Vector4d>& f, const WaveOptions& options, StageContext& ctx,
                      double progress_from, double progress_to) {
  const WaveProblem& problem = system.problem();
  const int nv = problem.num_vertices;
  const SparseMatrix& k_edge = system.edge_matrix();
  if (system.size() == 0) {
    LmOutcome out;
    out.stop_reason = "no free unknowns";
    return out;
  }

  // Eliminated components must be exactly 0 (they are not unknowns).
  system.scatter(system.gather(f), f);

  // Entries of the diagonal blocks, reused by every iteration.
  std::vector<std::array<int, 16>> block_entry(nv);
  for (int v = 0; v < nv; ++v)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c <= r; ++c)
        block_entry[v][4 * r + c] =
            system.is_free(v, r) && system.is_free(v, c) ? system.diagonal_entry(v, r, c) : -1;
  std::vector<int> diagonal(system.size());
  for (int v = 0; v < nv; ++v)
    for (int c = 0; c < 4; ++c)
      if (system.column(v, c) >= 0) diagonal[system.column(v, c)] = block_entry[v][5 * c];

  SparseMatrix lhs = k_edge;
  SparseMatrix damped = k_edge;
  SparseSolver solver;
  solver.analyze(lhs);

  double mean_diag = 0;
  for (int i : diagonal) mean_diag += k_edge.valuePtr()[i];
  mean_diag /= system.size();
  const double diag_floor = 1e-12 * std::max(mean_diag, 1e-300);
  Eigen::VectorXd gradient(system.size());

  auto energy_of = [&](const std::vector<Vector4d>& g) {
    return system.edge_energy(g) + vertex_energy(terms, g, w_a, w_b);
  };
  auto step_at = [&](const std::vector<Vector4d>& fv, double lambda, bool relinearize,
                     Eigen::VectorXd& delta) {
    if (relinearize) {
      // Gauss-Newton: K_E + sum_v J_v^T J_v, gradient K_E x + J_V^T r_V.
      std::copy(k_edge.valuePtr(), k_edge.valuePtr() + k_edge.nonZeros(), lhs.valuePtr());
      gradient = k_edge.selfadjointView<Eigen::Lower>() * system.gather(fv);
      for (int v = 0; v < nv; ++v) {
        const VertexResidual vr = vertex_residual(terms, fv[v], w_a, w_b);
        const Eigen::Matrix4d jtj = vr.J.transpose() * vr.J;
        const Eigen::Vector4d jtr = vr.J.transpose() * vr.r;
        for (int r = 0; r < 4; ++r) {
          const int cr = system.column(v, r);
          if (cr < 0) continue;
          gradient[cr] += jtr[r];
          for (int c = 0; c <= r; ++c) {
            const int entry = block_entry[v][4 * r + c];
            if (entry >= 0) lhs.valuePtr()[entry] += jtj(r, c);
          }
        }
      }
    }
    // Marquardt damping on a copy of the undamped diagonal.
    std::copy(lhs.valuePtr(), lhs.valuePtr() + lhs.nonZeros(), damped.valuePtr());
    for (int i : diagonal)
      damped.valuePtr()[i] += lambda * std::max(lhs.valuePtr()[i], diag_floor);
    solver.factorize(damped, "wave Gauss-Newton step");
    const Eigen::VectorXd x_delta = -solver.solve(gradient);
    for (int v = 0; v < nv; ++v)
      for (int c = 0; c < 4; ++c) {
        const int col = system.column(v, c);
        delta[4 * v + c] = col >= 0 ? x_delta[col] : 0.0;
      }
  };
  // The wave is cc = cos theta cos phi = g0 g2 on the PGP variables.
  std::vector<double> cc(nv);
  auto extrema_of = [&](const std::vector<Vector4d>& g, std::vector<int>& out) {
    for (int v = 0; v < nv; ++v) cc[v] = terms == VertexTerms::PairNorms ? g[v][0] * g[v][2] : g[v][0];
    return pl_extrema(problem, cc, out);
  };
  LmOutcome out = run_lm(f, options, ctx, progress_from, progress_to, energy_of, step_at, extrema_of);
  out.factorizations = out.iterations;
  return out;
}

int smallest_eigenvector(const BlockSystem& system, std::vector<Vector4d>& g,
                         const WaveOptions& options, StageContext& ctx, double progress_from,
                         double progress_to) {
  const WaveProblem& problem = system.problem();
  const int n = system.size();
  if (n == 0) return 0;
  Eigen::VectorXd mass(n);
  for (int v = 0; v < problem.num_vertices; ++v)
    for (int c = 0; c < 4; ++c)
      if (system.column(v, c) >= 0) mass[system.column(v, c)] = problem.vertex_area[v];

  const SparseMatrix& a = system.edge_matrix();
  double trace_a = 0;
  for (int j = 0; j < n; ++j) trace_a += a.coeff(j, j);
  const double sigma = options.init_shift * trace_a / mass.sum();
  SparseMatrix shifted = a;
  for (int j = 0; j < n; ++j) shifted.coeffRef(j, j) += sigma * mass[j];
  SparseSolver solver;
  solver.factorize(shifted, "wave initialization");

  Eigen::VectorXd x = system.gather(g);
  auto m_norm = [&](const Eigen::VectorXd& y) { return std::sqrt(y.dot(mass.cwiseProduct(y))); };
  const double norm0 = m_norm(x);
  if (!(norm0 > 0)) throw NumericalFailure("wave initialization: zero start vector");
  x /= norm0;
  double quotient = x.dot(a.selfadjointView<Eigen::Lower>() * x);
  int it = 0;
  while (it < options.init_inverse_iterations) {
    ctx.check_cancelled();
    Eigen::VectorXd y = solver.solve(Eigen::VectorXd(mass.cwiseProduct(x)));
    const double norm = m_norm(y);
    if (!(norm > 0) || !std::isfinite(norm))
      throw NumericalFailure("wave initialization: inverse iteration lost the vector");
    x = y / norm;
    ++it;
    const double next = x.dot(a.selfadjointView<Eigen::Lower>() * x);
    ctx.progress(progress_from + (progress_to - progress_from) * it /
                                     std::max(1, options.init_inverse_iterations),
                 "initialization, inverse iteration " + std::to_string(it));
    const bool converged = std::abs(quotient - next) <= options.init_eigen_tol * (next + sigma);
    quotient = next;
    if (converged) break;
  }
  system.scatter(x, g);
  return it;
}

}  // namespace wq::wave_detail
