#include "core/field/size_field.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>

#include "core/common/errors.h"
#include "core/field/frames.h"
#include "core/field/geometry.h"
#include "core/solve/sparse_solver.h"

namespace wq {

double SizeField::mu(int e) const { return std::exp(log_mu[e]); }
double SizeField::eta(int e) const { return std::exp(log_eta[e]); }

namespace {

// Fixed-point steps of the chart density normalization with user sizes, and
// the log ratio at which it stops.
constexpr int kLevelSteps = 8;
constexpr double kLevelTolerance = 1e-3;

// One face's edges mapped into its reference frame (eqs. 7-8).
struct FaceFrame {
  int edge[3];
  int slot_x[3];            // 0: mu~ of edge is the size along X-hat, 1: eta~
  Eigen::Vector3d eps[3];   // CCW edge vectors
  Eigen::Vector3d xhat[3], yhat[3];
  Eigen::Vector3d xt, yt;   // face frame X_T, Y_T
  double area = 0;
};

FaceFrame face_frame(const TriMesh& m, const EdgeFrames& fr, TriMesh::FaceHandle f) {
  FaceFrame ff;
  const Eigen::Vector3d n = face_normal(m, f);
  int j = 0;
  for (auto h : m.fh_range(f)) {
    ff.edge[j] = m.edge_handle(h).idx();
    ff.eps[j] = halfedge_vector(m, h);
    ++j;
  }
  Eigen::Vector3d x0 = edge_frame_x(m, fr, ff.edge[0], f.idx());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (j = 0; j < 3; ++j) {
    Eigen::Vector3d x = j == 0 ? x0 : edge_frame_x(m, fr, ff.edge[j], f.idx());
    Eigen::Vector3d y = n.cross(x);
    // argmax_r X[e0] . (R90^r X[e_j]) over r = 0..3: X, Y, -X, -Y.
    double d[4] = {x0.dot(x), x0.dot(y), -x0.dot(x), -x0.dot(y)};
    int r = 0;
    for (int k = 1; k < 4; ++k)
      if (d[k] > d[r]) r = k;
    Eigen::Vector3d rx = r == 0 ? x : r == 1 ? y : r == 2 ? Eigen::Vector3d(-x) : Eigen::Vector3d(-y);
    ff.xhat[j] = rx;
    ff.yhat[j] = n.cross(rx);
    ff.slot_x[j] = r & 1;
    sum += rx;
  }
  ff.xt = sum.norm() > 0 ? Eigen::Vector3d(sum.normalized()) : x0;
  ff.yt = n.cross(ff.xt);
  ff.area = face_area(m, f);
  return ff;
}

struct RowBuilder {
  std::vector<Eigen::Triplet<double>> trip;
  std::vector<double> rhs;
  int row(double b) {
    rhs.push_back(b);
    return static_cast<int>(rhs.size()) - 1;
  }
  void add(int r, int col, double v) { trip.emplace_back(r, col, v); }
};

}  // namespace

SizeProblem default_size_problem(const TriMesh& m, const EdgeFrames& fr, const FieldOptions& opt) {
  SizeProblem p;
  const bool iso = opt.target_mu == opt.target_eta;
  if (!iso) p.prior_parity = consistent_parity(m, fr, {});
  const double log_gamma = std::log(opt.target_mu / opt.target_eta);
  if (opt.w_aniso > 0)
    for (auto e : m.edges()) {
      double lg = iso ? 0.0 : (p.prior_parity[e.idx()] ? -log_gamma : log_gamma);
      p.ratios.push_back({e.idx(), lg, opt.w_aniso});
    }
  return p;
}

SizeField optimize_size_field(const TriMesh& m, const EdgeFrames& fr, const SizeProblem& prob,
                              const FieldOptions& opt, StageContext& ctx) {
  const int ne = static_cast<int>(m.n_edges()), nv = static_cast<int>(m.n_vertices());
  // Unknowns: per vertex the log sizes along X_v (slot 0) and Y_v (slot 1).
  // An edge's log size of slot s is the mean of its endpoints' values, each
  // taken through the matching (kappa odd swaps the slots): the per-edge
  // sizes of the paper with the vertex averaging of eq. 12 built in, and a
  // system as sparse as the mesh (2V unknowns instead of 2E).
  auto col = [&](int v, int slot) { return slot * nv + v; };
  std::vector<std::array<int, 2>> ends(ne);
  for (auto e : m.edges()) {
    auto h = m.halfedge_handle(e, 0);
    ends[e.idx()] = {m.from_vertex_handle(h).idx(), m.to_vertex_handle(h).idx()};
  }
  // The unknown that slot `slot` of edge e reads at its end `side`.
  auto edge_col = [&](int e, int slot, int side) {
    return col(ends[e][side], slot ^ (fr.matching[e][side] & 1));
  };
  RowBuilder rb;
  auto add_edge = [&](int r, int e, int slot, double c) {
    for (int side = 0; side < 2; ++side) rb.add(r, edge_col(e, slot, side), 0.5 * c);
  };
  // Slot `slot` of edge e in a vector of the unknowns (the mean of its ends).
  auto edge_value = [&](const Eigen::VectorXd& v, int e, int slot) {
    return 0.5 * (v[edge_col(e, slot, 0)] + v[edge_col(e, slot, 1)]);
  };

  // Curl rows (erratum 1 and 2: curl(X/mu) = 0, X with mu and Y with eta).
  std::vector<int> curl_rows;
  for (auto f : m.faces()) {
    FaceFrame ff = face_frame(m, fr, f);
    if (!(ff.area > 0)) continue;
    const double w = (opt.area_weighted_curl ? std::sqrt(ff.area) : 1.0) / ff.area;
    for (int dir = 0; dir < 2; ++dir) {
      const Eigen::Vector3d& t = dir == 0 ? ff.xt : ff.yt;
      double b = 0;
      for (int j = 0; j < 3; ++j) b += (dir == 0 ? ff.xhat[j] : ff.yhat[j]).dot(ff.eps[j]);
      int r = rb.row(w * b);
      curl_rows.push_back(r);
      for (int j = 0; j < 3; ++j) {
        // Slot of the size along X-hat (dir 0) or Y-hat (dir 1).
        int along = ff.slot_x[j] ^ dir;
        double c = w * t.dot(ff.eps[j]);
        switch (opt.curl_convention) {
          case CurlConvention::Corrected: break;
          case CurlConvention::PrintedSign: c = -c; break;
          case CurlConvention::PrintedPairing: along ^= 1; break;
        }
        add_edge(r, ff.edge[j], along, c);
      }
    }
  }
  ctx.check_cancelled();

  // Size rows: the user's constraints, and the weak prior on every edge.
  std::vector<int> size_rows;
  // The prior's rows and their rhs per unit of log shift: the chart density
  // is normalized through the prior's level.
  std::vector<std::pair<int, double>> prior_rows;
  // Slots a user size applies to: the prior steps aside there.
  std::vector<uint8_t> user(2 * ne, 0);
  for (const auto& s : prob.sizes) user[2 * s.edge + s.slot] = 1;
  for (const auto& s : prob.sizes) {
    double w = std::sqrt(s.weight);
    int r = rb.row(w * s.log_size);
    add_edge(r, s.edge, s.slot, w);
    size_rows.push_back(r);
  }
  {
    const double w = std::sqrt(opt.w_size * opt.size_prior_weight);
    const double lm = std::log(opt.target_mu), ln = std::log(opt.target_eta);
    for (int e = 0; e < ne; ++e) {
      bool swap = !prob.prior_parity.empty() && prob.prior_parity[e];
      for (int slot = 0; slot < 2; ++slot) {
        if (user[2 * e + slot]) continue;
        int r = rb.row(w * ((slot == 0) != swap ? lm : ln));
        add_edge(r, e, slot, w);
        size_rows.push_back(r);
        prior_rows.push_back({r, w});
      }
    }
  }

  // Anisotropy rows (eq. 13).
  std::vector<int> aniso_rows;
  for (const auto& a : prob.ratios) {
    if (a.weight <= 0) continue;
    double w = std::sqrt(a.weight);
    int r = rb.row(w * a.log_ratio);
    add_edge(r, a.edge, 0, w);
    add_edge(r, a.edge, 1, -w);
    aniso_rows.push_back(r);
  }

  // Smoothness (eq. 12): the cot Laplacian of the vertex values at interior
  // vertices; at boundary vertices the Laplacian along the boundary, so a
  // harmonic log size such as log r on an annulus costs nothing while the
  // boundary values are not left free.
  std::vector<double> cotw(ne);
  for (auto e : m.edges()) cotw[e.idx()] = cot_weight(m, e);
  const double ws = std::sqrt(opt.w_smooth);
  std::vector<int> smooth_rows;
  if (opt.w_smooth > 0)
    for (auto v : m.vertices()) {
      if (m.is_isolated(v)) continue;
      const bool boundary = m.is_boundary(v);
      std::vector<std::pair<TriMesh::HalfedgeHandle, double>> nbr;
      double inv_sum = 0;
      for (auto h : m.voh_range(v)) {
        auto e = m.edge_handle(h);
        if (!boundary) {
          nbr.push_back({h, cotw[e.idx()]});
        } else if (m.is_boundary(e)) {
          double inv = 1.0 / std::max(m.calc_edge_length(e), 1e-300);
          nbr.push_back({h, inv});
          inv_sum += inv;
        }
      }
      if (boundary) {
        if (nbr.size() != 2) continue;
        for (auto& [h, w] : nbr) w *= 2.0 / inv_sum;  // 1D Laplacian, weights summing to 2
      }
      for (int slot = 0; slot < 2; ++slot) {
        int r = rb.row(0.0);
        smooth_rows.push_back(r);
        double sum = 0;
        for (const auto& [h, w] : nbr) {
          auto e = m.edge_handle(h);
          int side = m.halfedge_handle(e, 0) == h ? 0 : 1;
          // kappa_vw = kappa(v,e) - kappa(w,e): odd couples m_v with n_w.
          int kvw = fr.matching[e.idx()][side] - fr.matching[e.idx()][1 - side];
          rb.add(r, col(m.to_vertex_handle(h).idx(), slot ^ (kvw & 1)), ws * w);
          sum += w;
        }
        rb.add(r, col(v.idx(), slot), -ws * sum);
      }
    }
  ctx.check_cancelled();

  const int ncols = 2 * nv;
  const int nrows = static_cast<int>(rb.rhs.size());
  SparseMatrix a(nrows, ncols);
  a.setFromTriplets(rb.trip.begin(), rb.trip.end());
  // The triplets and the transpose are dead before the factorization, the
  // pipeline's memory peak: freeing them took fandisk at 2000 quads from 527
  // to 457 MB of peak heap (563 to 519 MB peak RSS).
  std::vector<Eigen::Triplet<double>>().swap(rb.trip);
  Eigen::Map<const Eigen::VectorXd> b(rb.rhs.data(), nrows);
  SparseMatrix at = a.transpose();
  // Isolated vertices have no rows: pin them.
  auto pin_isolated = [&](SparseMatrix& normal_matrix) {
    for (auto v : m.vertices())
      if (m.is_isolated(v))
        for (int slot = 0; slot < 2; ++slot) normal_matrix.coeffRef(col(v.idx(), slot), col(v.idx(), slot)) += 1.0;
  };
  SparseMatrix normal = at * a;
  pin_isolated(normal);
  Eigen::VectorXd atb = at * b;
  // The solution's response to raising the prior's level by 1. The curl,
  // smoothness and anisotropy rows do not see a common shift of all logs,
  // so without user sizes it is 1 everywhere; user sizes hold their edges.
  Eigen::VectorXd atb_level;
  // The sizes the size and smoothness rows alone give (no curl): what the
  // clamp below measures the curl's deviation from, with user sizes.
  Eigen::VectorXd x_reference;
  if (!prob.sizes.empty()) {
    Eigen::VectorXd b_level = Eigen::VectorXd::Zero(nrows);
    for (const auto& [r, w] : prior_rows) b_level[r] = w;
    atb_level = at * b_level;
    if (opt.max_size_deviation > 0 && std::isfinite(opt.max_size_deviation)) {
      Eigen::VectorXd keep = Eigen::VectorXd::Zero(nrows);
      for (int r : size_rows) keep[r] = 1;
      for (int r : smooth_rows) keep[r] = 1;
      const SparseMatrix at_reference = at * keep.asDiagonal();
      SparseMatrix normal_reference = at_reference * a;
      pin_isolated(normal_reference);
      SparseSolver reference_solver;
      reference_solver.factorize(normal_reference, "size field (reference)");
      x_reference = reference_solver.solve(Eigen::VectorXd(at_reference * b));
    }
  }
  at = SparseMatrix();
  ctx.check_cancelled();
  const auto t0 = std::chrono::steady_clock::now();
  SparseSolver solver;
  solver.factorize(normal, "size field");
  Eigen::VectorXd x = solver.solve(atb);
  const Eigen::VectorXd x_level =
      prob.sizes.empty() ? Eigen::VectorXd(Eigen::VectorXd::Ones(ncols)) : solver.solve(atb_level);
  ctx.log().debug("fields: size field {} unknowns, {} nonzeros, solved in {:.3f} s ({})", ncols,
                  normal.nonZeros(),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                  SparseSolver::backend());
  if (!x.allFinite()) throw NumericalFailure("fields: the size-field solve produced non-finite values");

  // Per edge the log sizes' clamp: within max_size_deviation of the
  // targets' range, or with user sizes of the reference's range at the edge,
  // so a small user size does not free the curl everywhere else.
  std::vector<double> lo(ne, std::log(opt.min_chart_size)), hi(ne, std::log(opt.max_chart_size));
  if (opt.max_size_deviation > 0 && std::isfinite(opt.max_size_deviation)) {
    const double spread = std::log(std::max(1.0, opt.max_size_deviation));
    const double smallest = std::log(std::min(opt.target_mu, opt.target_eta));
    const double largest = std::log(std::max(opt.target_mu, opt.target_eta));
    for (int e = 0; e < ne; ++e) {
      double low = smallest, high = largest;
      if (x_reference.size()) {
        const double r0 = edge_value(x_reference, e, 0), r1 = edge_value(x_reference, e, 1);
        low = std::min(r0, r1);
        high = std::max(r0, r1);
      }
      lo[e] = std::max(lo[e], low - spread);
      hi[e] = std::min(hi[e], high + spread);
    }
  }
  auto clamp_log = [&](int e, double val) { return std::min(std::max(val, lo[e]), hi[e]); };
  // The edge log sizes of a solution, clamped.
  auto edge_sizes = [&](const Eigen::VectorXd& sol) {
    SizeField out;
    out.log_mu.resize(ne);
    out.log_eta.resize(ne);
    for (int e = 0; e < ne; ++e)
      for (int slot = 0; slot < 2; ++slot) {
        (slot == 0 ? out.log_mu : out.log_eta)[e] = clamp_log(e, edge_value(sol, e, slot));
      }
    return out;
  };
  // An edge slot's log shift per unit of the prior's level.
  auto level_response = [&](int e, int slot) { return edge_value(x_level, e, slot); };
  auto shift_logs = [&](SizeField& f, double shift) {
    if (shift == 0) return;
    for (int e = 0; e < ne; ++e) {
      f.log_mu[e] = clamp_log(e, f.log_mu[e] + shift * level_response(e, 0));
      f.log_eta[e] = clamp_log(e, f.log_eta[e] + shift * level_response(e, 1));
    }
  };
  SizeField sf = edge_sizes(x);
  // The chart count is the integral of 1/(mu eta) (ALGORITHM.md 8a), and the
  // curl rows leave the level of log mu, log eta free: the weak prior fixes
  // the mean of the logs, which by Jensen gives more charts than the targets
  // ask wherever the sizes vary. So the prior's level is raised (the curl is
  // unchanged) until the chart density where no user size applies
  // integrates to that area / (target_mu target_eta). Without user sizes
  // this shifts all logs by one constant.
  // The chart count of a size field over the targets' (the integral of
  // 1/(mu eta) over area / (target_mu target_eta)) on the edges free of user
  // sizes; 0 if it is not finite.
  auto chart_count_ratio = [&](const SizeField& f) {
    double density = 0, area = 0;
    for (auto fh : m.faces()) {
      const double a = face_area(m, fh) / 3;
      for (auto e : m.fe_range(fh)) {
        if (user[2 * e.idx()] || user[2 * e.idx() + 1]) continue;
        density += a * std::exp(-f.log_mu[e.idx()] - f.log_eta[e.idx()]);
        area += a;
      }
    }
    const double r = density * opt.target_mu * opt.target_eta / area;
    return density > 0 && area > 0 && std::isfinite(r) ? r : 0.0;
  };
  const bool normalize = opt.normalize_chart_density;
  // Without user sizes the level's response is 1 and one step is exact but
  // for the clamp; user sizes hold part of the surface, so it takes a few.
  const double count_ratio = normalize ? chart_count_ratio(sf) : 0.0;
  double shift = 0;
  if (count_ratio > 0) {
    const SizeField unshifted = sf;
    double ratio = count_ratio;
    const int steps = prob.sizes.empty() ? 1 : kLevelSteps;
    for (int step = 0; step < steps && ratio > 0 && (step == 0 || std::abs(std::log(ratio)) > kLevelTolerance);
         ++step) {
      shift += 0.5 * std::log(ratio);
      sf = unshifted;
      shift_logs(sf, shift);
      ratio = chart_count_ratio(sf);
    }
    ctx.log().debug("fields: chart density {:.4g} times the targets' where no user size applies, {:.4g} after a "
                    "level shift of {:.4g}", count_ratio, ratio, shift);
  }

  // Corner spacing (FieldOptions::fit_corner_spacing): per line the chart
  // sides P it holds along it, whole numbers wanted.
  std::vector<double> edge_len(ne);
  for (auto e : m.edges()) edge_len[e.idx()] = m.calc_edge_length(e);
  auto along_slot = [&](int e) {
    return std::abs(std::cos(fr.angle[e])) >= std::abs(std::sin(fr.angle[e])) ? 0 : 1;
  };
  auto sides_held = [&](const SizeField& f, const PhaseChain& c) {
    double p = 0;
    for (int e : c.edges)
      p += edge_len[e] * (std::abs(std::cos(fr.angle[e])) / f.mu(e) + std::abs(std::sin(fr.angle[e])) / f.eta(e));
    return p;
  };
  auto wanted_sides = [](double p, bool closed) {
    return closed ? nearest_sides_of_parity(p, 0) : std::max(1.0, std::round(p));
  };
  auto largest_mismatch = [&](const SizeField& f) {
    double worst = 0;
    for (const PhaseChain& c : prob.phase_chains) {
      const double p = sides_held(f, c);
      worst = std::max(worst, std::abs(p - wanted_sides(p, c.closed)));
    }
    return worst;
  };
  std::vector<EdgeLogTarget> spacing_targets;
  const double mismatch_before = largest_mismatch(sf);
  int fitted = 0;
  if (opt.fit_corner_spacing) {
    const Eigen::VectorXd x_free = x, atb_free = atb;
    const auto normal_free = normal;
    for (int round = 0;; ++round) {
      spacing_targets.clear();
      fitted = 0;
      std::vector<double> held;
      for (const PhaseChain& c : prob.phase_chains) held.push_back(sides_held(sf, c));
      const std::vector<int> parity = chart_side_parities(prob.phase_chains, held);
      for (size_t l = 0; l < prob.phase_chains.size(); ++l) {
        const PhaseChain& c = prob.phase_chains[l];
        const double p = held[l];
        // Fewer sides stretch the sizes along the line, more shrink them; a
        // shrink costs refinement (its square in vertices), so it has its
        // own limit.
        if (!(p > 0)) continue;
        const double stretch = p / nearest_sides_of_parity(p, parity[l]);
        if (stretch >= 1 ? stretch > opt.max_spacing_stretch : 1 / stretch > opt.max_spacing_shrink) continue;
        ++fitted;
        for (int e : c.edges) {
          const int slot = along_slot(e);
          // In the unshifted logs of the solve; the shift is applied again after.
          const double now = (slot == 0 ? sf.log_mu : sf.log_eta)[e] - shift * level_response(e, slot);
          // The curl rows stiffen as 1/h^2: the weight is relative to the
          // system's diagonal at the edge's ends.
          const double diag = 0.5 * (normal_free.coeff(edge_col(e, slot, 0), edge_col(e, slot, 0)) +
                                     normal_free.coeff(edge_col(e, slot, 1), edge_col(e, slot, 1)));
          spacing_targets.push_back({e, slot, now + std::log(stretch), opt.spacing_weight * diag});
        }
      }
      if (spacing_targets.empty()) {
        x = x_free;
        break;
      }
      // Rows on slots the prior already couples: the pattern, and with it
      // the analysis, stays.
      normal = normal_free;
      atb = atb_free;
      for (const EdgeLogTarget& t : spacing_targets) {
        const int cols[2] = {edge_col(t.edge, t.slot, 0), edge_col(t.edge, t.slot, 1)};
        for (int i = 0; i < 2; ++i) {
          for (int j = 0; j < 2; ++j) normal.coeffRef(cols[i], cols[j]) += 0.25 * t.weight;
          atb[cols[i]] += 0.5 * t.weight * t.log_size;
        }
      }
      ctx.check_cancelled();
      solver.factorize(normal, "size field (corner spacing)");
      x = solver.solve(atb);
      if (!x.allFinite()) throw NumericalFailure("fields: the size-field solve produced non-finite values");
      // The spacing rows now fix the level of the logs, and their targets
      // include the density shift.
      sf = edge_sizes(x);
      shift_logs(sf, shift);
      // Whole counts shrink lines more often than they stretch them (k and
      // k + 1 part at their geometric mean), and the sizes round the lines
      // follow: the chart count grows. The shift is
      // corrected by the count's excess and the fit made again.
      if (!normalize || round >= opt.spacing_count_rounds) break;
      const double excess = chart_count_ratio(sf);
      if (!(excess > 0) || std::abs(std::log(excess)) < opt.spacing_count_tolerance) break;
      shift += 0.5 * std::log(excess);
      sf = edge_sizes(x_free);
      shift_logs(sf, shift);
    }
  }
  sf.spacing_lines = static_cast<int>(prob.phase_chains.size());
  sf.spacing_fitted_lines = fitted;
  sf.spacing_mismatch_before = mismatch_before;
  sf.spacing_mismatch_after = spacing_targets.empty() ? mismatch_before : largest_mismatch(sf);
  // Energy terms at the solution, and the curl with uniform sizes before.
  Eigen::VectorXd res = a * x - b;
  for (int r : curl_rows) {
    sf.curl_before += b[r] * b[r];
    sf.curl_after += res[r] * res[r];
  }
  for (int r : size_rows) sf.size_term += res[r] * res[r];
  for (int r : aniso_rows) sf.aniso_term += res[r] * res[r];
  for (int r : smooth_rows) sf.smooth_term += res[r] * res[r];
  for (const EdgeLogTarget& t : spacing_targets) {
    const double val = edge_value(x, t.edge, t.slot);
    sf.size_term += t.weight * (val - t.log_size) * (val - t.log_size);
  }
  return sf;
}

double nearest_sides_of_parity(double held, int parity) {
  return parity ? std::max(1.0, 2 * std::round((held - 1) / 2) + 1) : std::max(2.0, 2 * std::round(held / 2));
}

std::vector<int> chart_side_parities(const std::vector<PhaseChain>& lines, const std::vector<double>& held) {
  const int n = static_cast<int>(lines.size());
  std::vector<int> parity(n, 0);
  auto cost = [&](int l, int par) { return std::abs(std::log(held[l] / nearest_sides_of_parity(held[l], par))); };
  // Corners as union-find nodes with the parity of their sign to the root's.
  std::map<int, int> index;
  std::vector<int> open;
  for (int l = 0; l < n; ++l)
    if (!lines[l].closed && lines[l].first != lines[l].last && held[l] > 0) {
      open.push_back(l);
      for (int v : {lines[l].first, lines[l].last}) index.emplace(v, static_cast<int>(index.size()));
    }
  const int nc = static_cast<int>(index.size());
  std::vector<int> parent(nc), rel(nc, 0);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x, int& par) {
    par = 0;
    while (parent[x] != x) par ^= rel[x], x = parent[x];
    return x;
  };
  std::sort(open.begin(), open.end(), [&](int a, int b) {
    const double da = std::abs(cost(a, 1) - cost(a, 0)), db = std::abs(cost(b, 1) - cost(b, 0));
    return da != db ? da > db : a < b;
  });
  for (int l : open) {
    int pa = 0, pb = 0;
    const int ra = find(index[lines[l].first], pa), rb = find(index[lines[l].last], pb);
    if (ra != rb) parent[rb] = ra, rel[rb] = pa ^ pb ^ (cost(l, 1) < cost(l, 0) ? 1 : 0);
  }
  std::vector<int> sign(nc);
  for (int c = 0; c < nc; ++c) find(c, sign[c]);
  std::vector<std::vector<int>> lines_at(nc);
  for (int l : open)
    for (int v : {lines[l].first, lines[l].last}) lines_at[index[v]].push_back(l);
  auto line_parity = [&](int l) { return sign[index[lines[l].first]] ^ sign[index[lines[l].last]]; };
  for (bool improved = true; improved;) {
    improved = false;
    for (int c = 0; c < nc; ++c) {
      double change = 0;
      for (int l : lines_at[c]) change += cost(l, line_parity(l) ^ 1) - cost(l, line_parity(l));
      if (change < -1e-12) sign[c] ^= 1, improved = true;
    }
  }
  for (int l : open) parity[l] = line_parity(l);
  return parity;
}

std::vector<PhaseChain> phase_chains(const TriMesh& m, const FeatureSet& fs) {
  std::vector<PhaseChain> out;
  for (const FeaturePolyline& pl : fs.polylines) {
    const auto& v = pl.vertices;
    if (v.size() < 2) continue;
    const bool loop = pl.closed || v.front() == v.back();
    if (!loop && !(fs.vertex_is_corner[v.front()] && fs.vertex_is_corner[v.back()])) continue;
    PhaseChain c;
    c.closed = loop;
    c.first = v.front();
    c.last = pl.closed ? v.front() : v.back();
    const size_t n = pl.closed ? v.size() : v.size() - 1;
    for (size_t i = 0; i < n; ++i) {
      auto h = m.find_halfedge(TriMesh::VertexHandle(v[i]), TriMesh::VertexHandle(v[(i + 1) % v.size()]));
      if (h.is_valid()) c.edges.push_back(m.edge_handle(h).idx());
    }
    if (!c.edges.empty()) out.push_back(std::move(c));
  }
  return out;
}

double phase_closure_rms(const TriMesh& m, const EdgeFrames& fr, const SizeField& sf) {
  double sum = 0;
  int n = 0;
  for (auto f : m.faces()) {
    FaceFrame ff = face_frame(m, fr, f);
    for (int dir = 0; dir < 2; ++dir) {
      double c = 0;
      for (int j = 0; j < 3; ++j) {
        int along = ff.slot_x[j] ^ dir;
        double size = along == 0 ? sf.mu(ff.edge[j]) : sf.eta(ff.edge[j]);
        c += kPi * (dir == 0 ? ff.xhat[j] : ff.yhat[j]).dot(ff.eps[j]) / size;
      }
      sum += c * c;
      ++n;
    }
  }
  return n ? std::sqrt(sum / n) : 0.0;
}

}  // namespace wq
