#include "core/wave/wave.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <string>

#include "core/common/errors.h"
#include "core/field/geometry.h"
#include "core/field/size_field.h"
#include "core/wave/block_system.h"
#include "core/wave/reduced_system.h"

namespace wq {

using Eigen::Vector4d;
using wave_detail::BlockSystem;

namespace {

std::string edge_name(int e) { return "edge " + std::to_string(e); }

WaveVertexKind feature_kind(const TriMesh& mesh, const FieldResult& fields, int v) {
  // Which of X_v, Y_v the feature edges at v run along: along X[e] when psi_e
  // is nearer 0 than pi/2, flipped by an odd matching.
  bool along_x = false, along_y = false;
  const auto vh = mesh.vertex_handle(v);
  for (auto heh : mesh.voh_range(vh)) {
    const int e = mesh.edge_handle(heh).idx();
    if (!fields.features.edge_is_feature[e]) continue;
    const double psi = fields.frames.angle[e];
    const bool along_edge_x = std::abs(std::cos(psi)) >= std::abs(std::sin(psi));
    const bool is_v0 = mesh.from_vertex_handle(mesh.halfedge_handle(mesh.edge_handle(heh), 0)) == vh;
    const int kappa = fields.frames.matching[e][is_v0 ? 0 : 1];
    const bool odd = (kappa & 1) != 0;
    (along_edge_x != odd ? along_x : along_y) = true;
  }
  if (along_x && !along_y) return WaveVertexKind::FeatureAlongX;
  if (along_y && !along_x) return WaveVertexKind::FeatureAlongY;
  return WaveVertexKind::FeatureMixed;
}

void check_options(const WaveOptions& o) {
  auto bad = [](const std::string& what) { throw InvalidInput("wave options: " + what); };
  if (!(o.w_norm >= 0) || !(o.w_rank >= 0)) bad("w_norm and w_rank must be >= 0");
  if (!(o.corner_norm_weight >= 0) || !std::isfinite(o.corner_norm_weight))
    bad("corner_norm_weight must be finite and >= 0");
  if (o.max_iterations < 0) bad("max_iterations must be >= 0");
  if (o.init_inverse_iterations < 1) bad("init_inverse_iterations must be >= 1");
  if (!(o.initial_damping > 0) || !(o.damping_decrease > 1) || !(o.damping_increase > 1) ||
      !(o.damping_increase_growth >= 1) || !(o.max_damping > o.initial_damping))
    bad("damping must be > 0, its factors > 1 (the increase's growth >= 1) and max_damping > initial_damping");
  if (!(o.init_shift > 0)) bad("init_shift must be > 0");
  if (!(o.relative_energy_tol >= 0) || !(o.step_tol >= 0) || !(o.absolute_energy_tol >= 0) ||
      !(o.init_eigen_tol >= 0))
    bad("tolerances must be >= 0");
  if (o.stall_window < 0 || !(o.stall_tolerance >= 0))
    bad("stall_window and stall_tolerance must be >= 0");
  if (o.structure_window < 0 || !(o.structure_min_amplitude >= 0))
    bad("structure_window and structure_min_amplitude must be >= 0");
  if (o.backtracking_steps < 0) bad("backtracking_steps must be >= 0");
  if (o.reuse_cg_iterations < 0 || !(o.reuse_cg_tolerance > 0))
    bad("reuse_cg_iterations must be >= 0 and reuse_cg_tolerance > 0");
}

// Unit angle pairs and their products (rank 1, unit norm by construction).
void normalize_pairs(std::vector<Vector4d>& g) {
  for (Vector4d& gv : g) {
    for (int p = 0; p < 2; ++p) {
      const double n = std::hypot(gv[2 * p], gv[2 * p + 1]);
      if (n > 1e-300) {
        gv[2 * p] /= n;
        gv[2 * p + 1] /= n;
      } else {  // a phase defect: any unit pair; the optimization moves it
        gv[2 * p] = 1.0;
        gv[2 * p + 1] = 0.0;
      }
    }
  }
}

std::vector<Vector4d> products(const std::vector<Vector4d>& g) {
  std::vector<Vector4d> f(g.size());
  for (size_t v = 0; v < g.size(); ++v)
    f[v] = Vector4d(g[v][0] * g[v][2], g[v][0] * g[v][3], g[v][1] * g[v][2], g[v][1] * g[v][3]);
  return f;
}

}  // namespace

WaveProblem make_wave_problem(const TriMesh& mesh, const FieldResult& fields,
                              const std::vector<double>& edge_length) {
  const size_t ne = mesh.n_edges(), nv = mesh.n_vertices();
  auto need = [&](size_t have, size_t want, const char* what) {
    if (have != want)
      throw InvalidInput(std::string("wave: ") + what + " has " + std::to_string(have) +
                         " entries for " + std::to_string(want) + " mesh elements");
  };
  need(fields.frames.angle.size(), ne, "edge frame angles");
  need(fields.frames.matching.size(), ne, "edge matchings");
  need(fields.sizes.log_mu.size(), ne, "log mu");
  need(fields.sizes.log_eta.size(), ne, "log eta");
  const bool has_features = !fields.features.vertex_is_feature.empty();
  if (has_features) {
    need(fields.features.vertex_is_feature.size(), nv, "feature vertex flags");
    need(fields.features.edge_is_feature.size(), ne, "feature edge flags");
  }
  const bool has_corners = !fields.features.vertex_is_corner.empty();
  if (has_corners) need(fields.features.vertex_is_corner.size(), nv, "corner flags");
  if (!edge_length.empty()) need(edge_length.size(), ne, "edge lengths");

  WaveProblem problem;
  problem.num_vertices = static_cast<int>(nv);
  problem.edges.resize(ne);
  std::vector<double> length(ne);
  for (size_t e = 0; e < ne; ++e) {
    const auto eh = mesh.edge_handle(static_cast<int>(e));
    const auto h0 = mesh.halfedge_handle(eh, 0);
    WaveEdge& ed = problem.edges[e];
    ed.v0 = mesh.from_vertex_handle(h0).idx();
    ed.v1 = mesh.to_vertex_handle(h0).idx();
    length[e] = edge_length.empty() ? (mesh.point(mesh.to_vertex_handle(h0)) -
                                       mesh.point(mesh.from_vertex_handle(h0)))
                                          .norm()
                                    : edge_length[e];
    const double mu = std::exp(fields.sizes.log_mu[e]);
    const double eta = std::exp(fields.sizes.log_eta[e]);
    const double psi = fields.frames.angle[e];
    if (!std::isfinite(mu) || !std::isfinite(eta) || !(mu > 0) || !(eta > 0))
      throw InvalidInput("wave: size field of " + edge_name(e) + " is not a positive finite number");
    if (!std::isfinite(psi)) throw InvalidInput("wave: frame angle of " + edge_name(e) + " is not finite");
    if (!std::isfinite(length[e]) || !(length[e] > 0))
      throw InvalidInput("wave: " + edge_name(e) + " has no positive length");
    // Eq. 15 in the edge frame: X[e].e-hat = cos psi, Y[e].e-hat = -sin psi.
    ed.alpha = M_PI * length[e] * std::cos(psi) / mu;
    ed.beta = -M_PI * length[e] * std::sin(psi) / eta;
    ed.k0 = fields.frames.matching[e][0];
    ed.k1 = fields.frames.matching[e][1];
  }

  problem.kind.assign(nv, WaveVertexKind::Free);
  for (size_t v = 0; v < nv; ++v) {
    if (has_corners && fields.features.vertex_is_corner[v])
      problem.kind[v] = WaveVertexKind::Corner;
    else if (has_features && fields.features.vertex_is_feature[v])
      problem.kind[v] = feature_kind(mesh, fields, static_cast<int>(v));
  }

  // Feature lines from corner to corner: the field stage's polylines, which
  // end at every corner and junction, with distinct corners at both ends.
  if (has_features && has_corners)
    for (const FeaturePolyline& pl : fields.features.polylines) {
      const std::vector<int>& pv = pl.vertices;
      if (pl.closed || pv.size() < 2 || pv.front() == pv.back()) continue;
      if (!fields.features.vertex_is_corner[pv.front()] || !fields.features.vertex_is_corner[pv.back()]) continue;
      CornerLine line;
      line.a = pv.front(), line.b = pv.back();
      for (size_t i = 0; i + 1 < pv.size(); ++i) {
        const auto h = mesh.find_halfedge(mesh.vertex_handle(pv[i]), mesh.vertex_handle(pv[i + 1]));
        if (!h.is_valid())
          throw InvalidInput("wave: feature polyline vertices " + std::to_string(pv[i]) + " and " +
                             std::to_string(pv[i + 1]) + " share no edge");
        line.edges.push_back(mesh.edge_handle(h).idx());
      }
      problem.corner_lines.push_back(std::move(line));
    }
  // Barycentric areas from the edge lengths (Heron), so overridden lengths
  // give consistent areas.
  problem.vertex_area.assign(nv, 0.0);
  for (auto fh : mesh.faces()) {
    double l[3] = {0, 0, 0};
    int corner[3] = {0, 0, 0};
    int k = 0;
    for (auto heh : mesh.fh_range(fh)) {
      if (k == 3) throw InvalidInput("wave: face " + std::to_string(fh.idx()) + " is not a triangle");
      l[k] = length[mesh.edge_handle(heh).idx()];
      corner[k] = mesh.to_vertex_handle(heh).idx();
      ++k;
    }
    if (k != 3) throw InvalidInput("wave: face " + std::to_string(fh.idx()) + " is not a triangle");
    const double s = 0.5 * (l[0] + l[1] + l[2]);
    const double area = std::sqrt(std::max(0.0, s * (s - l[0]) * (s - l[1]) * (s - l[2])));
    for (int c : corner) problem.vertex_area[c] += area / 3.0;
  }
  // Isolated or degenerate-only vertices still need a positive mass.
  double mean_area = 0;
  for (double a : problem.vertex_area) mean_area += a;
  mean_area = nv ? mean_area / nv : 1.0;
  if (!(mean_area > 0)) mean_area = 1.0;
  for (double& a : problem.vertex_area)
    if (!(a > 0)) a = 1e-6 * mean_area;
  return problem;
}

CornerParity corner_parity(const WaveProblem& problem, const std::vector<Vector4d>& f) {
  if (static_cast<int>(f.size()) != problem.num_vertices)
    throw InvalidInput("corner parity: " + std::to_string(f.size()) + " values for " +
                       std::to_string(problem.num_vertices) + " vertices");
  CornerParity out;
  const int ne = static_cast<int>(problem.edges.size());
  for (const CornerLine& line : problem.corner_lines) {
    if (line.a < 0 || line.a >= problem.num_vertices || line.b < 0 || line.b >= problem.num_vertices)
      throw InvalidInput("corner parity: a corner line ends at a vertex outside the problem");
    double sides = 0;
    for (int e : line.edges) {
      if (e < 0 || e >= ne) throw InvalidInput("corner parity: a corner line names " + edge_name(e) + ", not in the problem");
      sides += (std::abs(problem.edges[e].alpha) + std::abs(problem.edges[e].beta)) / kPi;
    }
    if (!(sides > 0)) continue;
    ++out.lines;
    const double odd = nearest_sides_of_parity(sides, 1), even = nearest_sides_of_parity(sides, 0);
    const double off_odd = std::abs(std::log(sides / odd)), off_even = std::abs(std::log(sides / even));
    if (off_odd == off_even) continue;
    const bool opposite = (f[line.a][0] < 0) != (f[line.b][0] < 0);
    out.violated += opposite != (off_odd < off_even);
  }
  return out;
}

WaveAmplitude wave_amplitude(const WaveProblem& problem, const std::vector<Vector4d>& f, double weak_below) {
  if (static_cast<int>(f.size()) != problem.num_vertices || problem.kind.size() != f.size())
    throw InvalidInput("wave amplitude: " + std::to_string(f.size()) + " values for " +
                       std::to_string(problem.num_vertices) + " vertices");
  WaveAmplitude out;
  out.amplitude.reserve(f.size());
  size_t unit = 0;
  for (size_t v = 0; v < f.size(); ++v) {
    const double a = f[v].norm();
    out.amplitude.push_back(a);
    unit += a >= 0.9 && a <= 1.1;
    if (problem.kind[v] != WaveVertexKind::Corner) continue;
    out.corner_amplitude.push_back(std::abs(f[v][0]));
    out.weak_corners += std::abs(f[v][0]) < weak_below;
  }
  out.unit_share = f.empty() ? 0.0 : static_cast<double>(unit) / static_cast<double>(f.size());
  return out;
}

WaveEnergy wave_energy(const WaveProblem& problem, const std::vector<Vector4d>& f, double w_norm,
                       double w_rank) {
  if (static_cast<int>(f.size()) != problem.num_vertices)
    throw InvalidInput("wave energy: " + std::to_string(f.size()) + " values for " +
                       std::to_string(problem.num_vertices) + " vertices");
  const wave_detail::EdgeRows rows = wave_detail::wave_rows(problem);
  WaveEnergy energy;
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    const Vector4d& fi = f[problem.edges[e].v0];
    const Vector4d& fj = f[problem.edges[e].v1];
    for (int r = 0; r < 2; ++r) {
      const auto& co = rows.coeff[2 * e + r];
      double res = 0;
      for (int c = 0; c < 4; ++c) res += co[c] * fi[c] + co[4 + c] * fj[c];
      energy.edge += res * res;
    }
  }
  for (const Vector4d& fv : f) {
    const double n = fv.squaredNorm() - 1.0;
    const double h = fv[0] * fv[3] - fv[1] * fv[2];
    energy.norm += w_norm * n * n;
    energy.rank += w_rank * h * h;
  }
  return energy;
}

std::vector<double> wave_vertex_residual(const WaveProblem& problem, const std::vector<Vector4d>& f,
                                         double w_norm, double w_rank) {
  if (static_cast<int>(f.size()) != problem.num_vertices)
    throw InvalidInput("wave residual: " + std::to_string(f.size()) + " values for " +
                       std::to_string(problem.num_vertices) + " vertices");
  const wave_detail::EdgeRows rows = wave_detail::wave_rows(problem);
  std::vector<double> out(problem.num_vertices, 0.0);
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    const int i = problem.edges[e].v0, j = problem.edges[e].v1;
    for (int r = 0; r < 2; ++r) {
      const auto& co = rows.coeff[2 * e + r];
      double res = 0;
      for (int c = 0; c < 4; ++c) res += co[c] * f[i][c] + co[4 + c] * f[j][c];
      out[i] += 0.5 * res * res;
      out[j] += 0.5 * res * res;
    }
  }
  for (int v = 0; v < problem.num_vertices; ++v) {
    const double n = f[v].squaredNorm() - 1.0;
    const double h = f[v][0] * f[v][3] - f[v][1] * f[v][2];
    out[v] += w_norm * n * n + w_rank * h * h;
  }
  return out;
}

WaveResult solve_wave(const WaveProblem& problem, const WaveOptions& options, StageContext& ctx) {
  check_options(options);
  const int nv = problem.num_vertices;
  if (nv <= 0) throw InvalidInput("wave: the mesh has no vertices");
  if (static_cast<int>(problem.kind.size()) != nv ||
      static_cast<int>(problem.vertex_area.size()) != nv)
    throw InvalidInput("wave: per-vertex data does not match the vertex count");
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    const WaveEdge& ed = problem.edges[e];
    if (ed.v0 < 0 || ed.v0 >= nv || ed.v1 < 0 || ed.v1 >= nv || ed.v0 == ed.v1)
      throw InvalidInput("wave: " + edge_name(static_cast<int>(e)) + " has invalid endpoints");
    if (!std::isfinite(ed.alpha) || !std::isfinite(ed.beta))
      throw InvalidInput("wave: phase increments of " + edge_name(static_cast<int>(e)) +
                         " are not finite");
  }

  const auto t0 = std::chrono::steady_clock::now();
  WaveResult result;
  result.init = options.init;
  result.method = options.method;
  std::mt19937 rng(options.seed);
  const double init_end = 0.3;

  std::vector<Vector4d> f;
  const bool pgp_needed = options.method == WaveMethod::Indirect || options.init == WaveInit::Pgp;
  if (pgp_needed) {
    // The PGP-style variables g = (cos theta, sin theta, cos phi, sin phi).
    BlockSystem pgp(problem, wave_detail::pgp_rows(problem), wave_detail::pgp_free_bits(problem));
    std::vector<Vector4d> g(nv, Vector4d::Zero());
    if (options.init == WaveInit::Seed) {
      std::uniform_int_distribution<int> pick(0, nv - 1);
      g[pick(rng)] = Vector4d(1, 0, 1, 0);
    } else {
      // Start (r, 0, r, 0): every matching Q_kappa maps it to itself, so the
      // iteration does not depend on the representatives (gauge test).
      std::uniform_real_distribution<double> uni(0.5, 1.5);
      for (int v = 0; v < nv; ++v) {
        const double r = uni(rng);
        g[v] = Vector4d(r, 0, r, 0);
      }
      result.init_iterations =
          wave_detail::smallest_eigenvector(pgp, g, options, ctx, 0.0, init_end);
      normalize_pairs(g);
    }
    if (options.method == WaveMethod::Indirect) {
      result.init_energy = wave_energy(problem, products(g), options.w_norm, options.w_rank).total();
      const auto lm = wave_detail::minimize_lm(pgp, wave_detail::VertexTerms::PairNorms,
                                               options.w_norm, options.w_norm, g, options, ctx,
                                               init_end, 1.0);
      result.iterations = lm.iterations;
      result.factorizations = lm.factorizations;
      result.accepted_steps = lm.accepted;
      result.energy_history = lm.energy;
      result.stop_reason = lm.stop_reason;
    }
    f = products(g);
  }

  if (options.method == WaveMethod::Direct) {
    wave_detail::ReducedWaveSystem wave(problem);
    if (options.init == WaveInit::Linear) {
      f = wave.initialize(options, ctx, result.init_iterations, 0.0, init_end);
    } else if (options.init == WaveInit::Seed) {
      f.assign(nv, Vector4d::Zero());
      std::uniform_int_distribution<int> pick(0, nv - 1);
      f[pick(rng)] = Vector4d(1, 0, 0, 0);
    }
    result.init_energy = wave_energy(problem, f, options.w_norm, options.w_rank).total();
    const auto lm = wave.minimize(f, options, ctx, init_end, 1.0);
    result.iterations = lm.iterations;
    result.factorizations = lm.factorizations;
    result.accepted_steps = lm.accepted;
    result.energy_history = lm.energy;
    result.stop_reason = lm.stop_reason;
  }

  const WaveEnergy energy = wave_energy(problem, f, options.w_norm, options.w_rank);
  result.edge_energy = energy.edge;
  result.norm_energy = energy.norm;
  result.rank_energy = energy.rank;
  result.vertex_residual = wave_vertex_residual(problem, f, options.w_norm, options.w_rank);
  result.corner_parity = corner_parity(problem, f);
  result.amplitude = wave_amplitude(problem, f);
  result.f = std::move(f);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ctx.log().info(
      "wave: {} vertices, {} init, {} method: {} inverse iterations, {} LM iterations ({} accepted, "
      "{} factorizations, {}); E = {:.3e} (edge {:.3e}, norm {:.3e}, rank {:.3e}); corner parity violated on {} "
      "of {} lines; |f| in [0.9, 1.1] at {:.1f} % of the vertices, {} of {} corners with |cc| < 0.5; {:.3f} s",
      nv, options.init == WaveInit::Linear ? "linear" : options.init == WaveInit::Seed ? "seed" : "pgp",
      options.method == WaveMethod::Direct ? "direct" : "indirect", result.init_iterations,
      result.iterations, result.accepted_steps, result.factorizations, result.stop_reason, energy.total(), energy.edge,
      energy.norm, energy.rank, result.corner_parity.violated, result.corner_parity.lines,
      100 * result.amplitude.unit_share, result.amplitude.weak_corners, result.amplitude.corner_amplitude.size(),
      seconds);
  ctx.progress(1.0, "done");
  return result;
}

WaveResult solve_wave(const Surface& surface, const FieldResult& fields, const WaveOptions& options,
                      StageContext& ctx) {
  const WaveProblem problem = make_wave_problem(surface.mesh, fields);
  return solve_wave(problem, options, ctx);
}

}  // namespace wq
