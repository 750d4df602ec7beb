#pragma once
// The size fields mu, eta (ZHLB eqs. 3-14; ALGORITHM.md §4) as one linear
// least-squares problem in the log sizes, solved by sparse Cholesky.
#include <vector>

#include "core/common/context.h"
#include "core/field/fields.h"

namespace wq {

// log size wanted for one slot of one edge (slot 0: mu, along X[e]; 1: eta).
struct EdgeLogTarget {
  int edge = -1;
  int slot = 0;
  double log_size = 0.0;
  double weight = 1.0;  // w_z of this row
};

// mu~ - eta~ wanted on one edge (log of gamma = size along X / size along Y).
struct EdgeRatioTarget {
  int edge = -1;
  double log_ratio = 0.0;
  double weight = 0.3;  // w_a of this row
};

// A feature line whose ends fix the wave's phase: between two corners
// (closed = false) or closed (closed = true, also a line from a corner back
// to itself). Its edges in order.
struct PhaseChain {
  std::vector<int> edges;
  bool closed = false;
  int first = -1, last = -1;  // its end corners (mesh vertices); equal for a closed line
};

// The parity of the number of chart sides each line should hold (1 odd, 0
// even), given the sides it holds now. The wave's sign flips once per chart
// side, so the corners' signs fix every open line's parity: odd between
// corners of opposite signs. Lines round a cycle of corners must agree,
// which rounding each to its nearest whole count need not do (a line of 3.3
// sides beside two of 1.7 whose far ends meet at one corner). The corners'
// signs are chosen to keep the summed cost |log(held / count)| low, with the
// count each line then gets the nearest of its parity: lines joined in
// order of how much their parity matters, then single sign flips while
// they lower the cost. Closed lines are even.
std::vector<int> chart_side_parities(const std::vector<PhaseChain>& lines, const std::vector<double>& held);

// The whole count of chart sides nearest `held` with that parity (at least 1
// odd, 2 even).
double nearest_sides_of_parity(double held, int parity);

struct SizeProblem {
  std::vector<EdgeLogTarget> sizes;    // user size constraints (eq. 11)
  std::vector<EdgeRatioTarget> ratios; // anisotropy (eq. 13)
  // Every edge also weakly prefers the global targets (weight w_z times
  // FieldOptions::size_prior_weight): it fixes the constants of the curl rows
  // like the mean row of ALGORITHM.md §4 does, and keeps the normal
  // equations sparse where a mean row would fill them.
  std::vector<uint8_t> prior_parity;  // per edge: target_mu applies to eta~ when 1
  std::vector<PhaseChain> phase_chains;  // FieldOptions::fit_corner_spacing
};

// The feature lines of `features` whose ends fix the wave's phase.
std::vector<PhaseChain> phase_chains(const TriMesh& mesh, const FeatureSet& features);

// The anisotropy rows by default: every edge prefers gamma = target_mu /
// target_eta with weight w_a (isotropy when the targets agree), with the
// first direction made consistent by consistent_parity.
SizeProblem default_size_problem(const TriMesh& mesh, const EdgeFrames& frames,
                                 const FieldOptions& options);

// Solves eq. 14 (curl + size + smoothness + anisotropy) for the log sizes.
SizeField optimize_size_field(const TriMesh& mesh, const EdgeFrames& frames,
                              const SizeProblem& problem, const FieldOptions& options,
                              StageContext& ctx);

// Per-face phase closure of the wave, sum over the face's edges of
// pi (X-hat . eps) / mu, as RMS over faces (ALGORITHM.md §4 tests).
double phase_closure_rms(const TriMesh& mesh, const EdgeFrames& frames, const SizeField& sizes);

}  // namespace wq
