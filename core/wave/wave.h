#pragma once
// Paper §5 / ALGORITHM.md §5: the standing wave cos(theta) cos(phi) as four
// unknowns per vertex, f = (cc, cs, sc, ss), by Gauss-Newton/LM on eq. 19
// with the hard constraints of eqs. 20-21 eliminated.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/common/context.h"
#include "core/field/fields.h"
#include "core/mesh/surface.h"

namespace wq {

// Linear: smallest eigenvector of eq. 19's edge energy on cc with (cs, sc, ss)
//   minimized out, projected per vertex to unit rank 1 (one scalar V x V
//   factorization; the default).
// Seed: the paper's, all zero but one random vertex (1, 0, 0, 0).
// Pgp: ALGORITHM.md §5's PGP-style eigenvector on (cos, sin, cos, sin)
//   (a 4V x 4V factorization: costlier, kept for comparison).
enum class WaveInit { Linear, Seed, Pgp };
enum class WaveMethod { Direct, Indirect };

struct WaveOptions {
  double w_norm = 0.15;  // w1
  double w_rank = 0.15;  // w2
  // [derived, direct method] Eq. 21 leaves a corner only cc, and with w1
  // alone a corner whose neighbours' phases disagree ends near cc = 0
  // instead of at an extremum (block at 2000 quads: 32 of 93 corners below
  // |cc| = 0.5, fandisk 4 of 23): a node of the layout that the wave does
  // not support. The LM weights the normalization at corners this many
  // times w1; 30 holds every corner of both above 0.5. The reported
  // energies are eq. 19's own. 1 = the paper's, the default (see
  // FieldOptions::fit_corner_spacing for what 30 does to the charts).
  double corner_norm_weight = 1.0;
  WaveInit init = WaveInit::Linear;
  WaveMethod method = WaveMethod::Direct;
  int max_iterations = 200;          // LM iterations (factorizations), accepted or not
  double relative_energy_tol = 1e-8;  // stop when an accepted step lowers E by less
  double step_tol = 1e-7;             // stop when max |delta| is below
  double absolute_energy_tol = 1e-22;  // stop when E is below (exact solutions)
  // Stall [derived]: stop when E fell by less than stall_tolerance (relative)
  // over the last stall_window accepted steps. From the linear init the
  // wave's extrema and charts settle within a few tens of steps, then E
  // creeps down by 1e-4..1e-5 per step for the rest of the 200; see
  // tests/bench/bench_wave.cpp. stall_window = 0 turns it off (the spec's
  // three criteria alone).
  int stall_window = 10;
  double stall_tolerance = 3e-3;
  // Structure [derived]: stop when the PL extrema of cc (vertices above or
  // below all their edge neighbours, with their signs) have stayed the same
  // over the last structure_window accepted steps and each has |cc| >=
  // structure_min_amplitude: the msc's charts hang on those extrema, and
  // the energy's slow tail after they settle leaves its counts as they are
  // (tests/bench/bench_wave_msc.cpp). The floor is 0 by default: on fandisk
  // a few weak extrema (|cc| < 0.5, the msc's sanity threshold) persist to
  // the 200th step, so any floor above them disables the rule.
  // structure_window = 0 turns it off.
  int structure_window = 3;
  double structure_min_amplitude = 0.0;
  // Backtracking [derived]: after a rejected step, try it halved up to this
  // many times (an energy evaluation each, no factorization) and accept the
  // first that lowers E; only when none does is lambda raised and the
  // system refactorized. 0 = the spec's plain LM, the default: on the torus
  // at 2000 quads it reaches a lower E whose charts are worse (8 charts, 13
  // invalid, against 14 and 6 without; tests/bench/bench_wave_msc.cpp).
  int backtracking_steps = 0;
  // Factorization reuse [derived, direct method]: solve a step's Schur
  // system by conjugate gradients preconditioned with the last factorization,
  // at most reuse_cg_iterations of them to a relative residual of
  // reuse_cg_tolerance, and factorize afresh only when that fails. The
  // system changes little between steps (only the per-vertex terms and
  // lambda), and an LM step needs no exact solve: the energy test decides.
  // 0 = factorize every step.
  int reuse_cg_iterations = 8;
  double reuse_cg_tolerance = 1e-3;
  double initial_damping = 1e-4;      // lambda of the first LM step
  double damping_decrease = 3.0;      // lambda /= this after an accepted step
  double damping_increase = 4.0;      // lambda *= this after a rejected step
  // [derived] Each further rejection in a row multiplies the increase by
  // this (Nielsen's nu <- 2 nu): after the steps near Gauss-Newton (lambda
  // 1e-9) lambda must climb by 1e4..1e6 before a step is accepted again,
  // which the fixed factor of 4 takes 7..11 rejections for (fandisk). With
  // damping_increase = 2 and a growth of 2, over fandisk, torus, eight,
  // 3holes, hemisphere, bunny_decimated, modular_universal_joint and
  // casting at 2000 quads: 391 LM iterations instead of 460 and the same
  // msc counts on six of them, but one more invalid region on casting and
  // on modular_universal_joint (tests/bench/bench_wave_msc.cpp). 1 = a fixed
  // factor, the default.
  double damping_increase_growth = 1.0;
  double max_damping = 1e12;          // give up improving beyond this lambda
  // Linear initialization: inverse iterations for the smallest eigenvector
  // of the PGP-style energy, and the shift that keeps the matrix definite
  // (relative to trace(A)/trace(M)).
  int init_inverse_iterations = 30;
  double init_eigen_tol = 1e-10;  // relative change of the Rayleigh quotient
  double init_shift = 1e-6;
  unsigned seed = 1;  // seed vertex (paper init) and the inverse iteration's start
};

// How a vertex is constrained. Features carry the direction they run along
// in the vertex's own frame: along X_v the phase phi is constant on them
// (sin phi = 0), along Y_v theta is.
enum class WaveVertexKind : uint8_t { Free, FeatureAlongX, FeatureAlongY, FeatureMixed, Corner };

// One edge of eq. 15-16 in its own frame: the phase increments from v0 to
// v1 (alpha along X[e] over mu, beta along Y[e] over eta) and the matchings
// kappa(v0,e), kappa(v1,e) with X_v = R90^kappa X[e].
struct WaveEdge {
  int v0 = -1, v1 = -1;
  double alpha = 0, beta = 0;
  int8_t k0 = 0, k1 = 0;
};

// A feature line between two distinct corners, as the edges of the problem
// from corner a to corner b.
struct CornerLine {
  int a = -1, b = -1;
  std::vector<int> edges;
};

// Everything eq. 19 reads. The wave never looks at positions, only at edge
// lengths through alpha/beta, so a test may build a problem on a mesh whose
// geometry is not its embedding (a flat torus).
struct WaveProblem {
  int num_vertices = 0;
  std::vector<WaveEdge> edges;
  std::vector<WaveVertexKind> kind;  // per vertex
  std::vector<double> vertex_area;   // barycentric area, the init's mass matrix
  std::vector<CornerLine> corner_lines;  // read by corner_parity only
};

// Builds the problem from the refined mesh and its fields. `edge_length`
// (per edge) overrides the lengths taken from positions; the vertex areas
// follow from the lengths. Throws InvalidInput when the fields do not match
// the mesh (sizes, non-positive or non-finite mu/eta), naming the edge.
WaveProblem make_wave_problem(const TriMesh& mesh, const FieldResult& fields,
                              const std::vector<double>& edge_length = {});

// Corner parity (ALGORITHM.md §5 pitfalls): the wave has an extremum at
// every corner, and along a feature line its sign flips once per chart side,
// so a line holding P chart sides (sum of (|alpha| + |beta|) / pi over its
// edges) wants an odd count of sides, corners of opposite signs, or an even
// count, equal signs: whichever whole count k (at least 1) is nearer P in
// ratio, |log(P / k)|. A line whose corners have the other relation makes
// the wave compress or stretch along it by a chart side. Lines equally near
// both are counted as satisfied.
struct CornerParity {
  int lines = 0;
  int violated = 0;
};
CornerParity corner_parity(const WaveProblem& problem, const std::vector<Eigen::Vector4d>& f);

// The post-conditions of ALGORITHM.md §5: a unit wave has |f| = 1 at every
// vertex and an extremum, |cc| = 1, at every corner (there cs = sc = ss = 0).
// Where the chart sides along a feature line do not fit between its corners,
// the wave can lose its amplitude at a corner instead of compressing along
// the line; a corner with |cc| below weak_below (the msc's sanity threshold)
// is a node of the layout that the wave does not support.
struct WaveAmplitude {
  std::vector<double> amplitude;         // |f| per vertex
  double unit_share = 0;                 // share of the vertices with |f| in [0.9, 1.1]
  std::vector<double> corner_amplitude;  // |cc| per corner, in vertex order
  int weak_corners = 0;                  // corners with |cc| < weak_below
};
WaveAmplitude wave_amplitude(const WaveProblem& problem, const std::vector<Eigen::Vector4d>& f,
                             double weak_below = 0.5);

// The terms of eq. 19 for a given f (the edge term is the sum over both
// rows of every edge).
struct WaveEnergy {
  double edge = 0, norm = 0, rank = 0;
  double total() const { return edge + norm + rank; }
};
WaveEnergy wave_energy(const WaveProblem& problem, const std::vector<Eigen::Vector4d>& f,
                       double w_norm, double w_rank);
// Per-vertex share of eq. 19: half of each edge row touching the vertex plus
// its own normalization and rank terms; sums to the total.
std::vector<double> wave_vertex_residual(const WaveProblem& problem,
                                         const std::vector<Eigen::Vector4d>& f, double w_norm,
                                         double w_rank);

struct WaveResult {
  std::vector<Eigen::Vector4d> f;  // per vertex (cc, cs, sc, ss)
  int iterations = 0;               // LM iterations of the final optimization
  double edge_energy = 0, norm_energy = 0, rank_energy = 0;  // eq. 19 at f
  std::vector<double> vertex_residual;  // per vertex, for the dump
  double cc(int v) const { return f[v][0]; }

  WaveInit init = WaveInit::Linear;
  WaveMethod method = WaveMethod::Direct;
  int accepted_steps = 0;
  int init_iterations = 0;       // inverse iterations of the linear init
  int factorizations = 0;        // of the LM steps (fewer than iterations with reuse)
  CornerParity corner_parity;    // of the result
  WaveAmplitude amplitude;       // of the result
  double init_energy = 0;        // eq. 19 right after the initialization
  std::vector<double> energy_history;  // optimized energy after init and each accepted step
  std::string stop_reason;
  double energy() const { return edge_energy + norm_energy + rank_energy; }
};

WaveResult solve_wave(const WaveProblem& problem, const WaveOptions& options, StageContext& ctx);

WaveResult solve_wave(const Surface& surface, const FieldResult& fields,
                      const WaveOptions& options, StageContext& ctx);

}  // namespace wq
