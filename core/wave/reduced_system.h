#pragma once
// Internal to core/wave: eq. 19's Gauss-Newton/LM step solved on cc alone.
//
// Why this is exact: the row r_ij = cc_j - c~_ij . f_i holds the non-cc
// components t_i = (cs, sc, ss)_i only through its source vertex i, and the
// vertex terms are per vertex. So the t-block of the normal matrix is block
// diagonal (3x3 per vertex) and eliminates exactly, leaving a V x V scalar
// Schur complement S on cc with the two-ring pattern. Factorizing S costs a
// small fraction of the 4V x 4V system (64x fewer flops per supernode).
// The pattern is analysed once and serves the initialization and every LM
// iteration.
#include <vector>

#include <Eigen/Core>

#include "core/common/context.h"
#include "core/solve/sparse_solver.h"
#include "core/wave/block_system.h"
#include "core/wave/wave.h"

namespace wq::wave_detail {

class ReducedWaveSystem {
 public:
  explicit ReducedWaveSystem(const WaveProblem& problem);

  // LM on eq. 19 over the free components (eqs. 20-21 eliminated), in place.
  LmOutcome minimize(std::vector<Eigen::Vector4d>& f, const WaveOptions& options, StageContext& ctx,
                     double progress_from, double progress_to);

  // Linear initialization: the smallest eigenvector of the edge energy
  // against the cc mass (t minimized out), each vertex then projected to
  // the nearest unit rank-1 f that meets its constraints.
  std::vector<Eigen::Vector4d> initialize(const WaveOptions& options, StageContext& ctx,
                                          int& iterations, double progress_from, double progress_to);

  double energy(const std::vector<Eigen::Vector4d>& f, double w_norm, double w_rank) const;

 private:
  struct Assembly;
  // Builds S and its right-hand side for the given linearization; keeps what
  // back-substitution needs.
  void assemble(const std::vector<Eigen::Vector4d>* f, double w_norm, double w_rank, double lambda,
                double cc_shift, double t_regularization, bool with_gradient);
  Eigen::VectorXd back_substitute(const Eigen::VectorXd& delta_cc) const;

  const WaveProblem* problem_;
  int nv_ = 0;
  // Free t components per vertex (indices 1..3 of f).
  std::vector<std::array<int, 3>> t_comp_;
  std::vector<int> nt_;
  // Outgoing rows per source vertex (CSR): target and c~ = P^T c in the
  // source's gauge.
  std::vector<int> row_start_, row_target_;
  std::vector<Eigen::Vector4d> row_coeff_;
  // Closed star per vertex (self first, then distinct targets) and the
  // position in S's values of each lower pair of it.
  std::vector<int> star_start_, star_;
  std::vector<int> pair_start_, pair_pos_;
  std::vector<int> diag_pos_;
  SparseMatrix s_;
  Eigen::VectorXd rhs_;
  // Per vertex, from the last assembly: A_tt^{-1} (nt x nt), B (nt x |star|),
  // and g_t.
  std::vector<Eigen::Matrix3d> a_inv_;
  std::vector<double> b_;  // 3 * |star| per vertex, at 3 * star_start
  std::vector<Eigen::Vector3d> g_t_;
  SparseSolver solver_;
  bool analyzed_ = false;
};

}  // namespace wq::wave_detail
