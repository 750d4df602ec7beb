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
#include <array>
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

  // Eq. 19 with the normalization weighted w_norm_corner at corners
  // (WaveOptions::corner_norm_weight).
  double energy(const std::vector<Eigen::Vector4d>& f, double w_norm, double w_rank, double w_norm_corner) const;

 private:
  // Builds S and its right-hand side for the given linearization; keeps what
  // back-substitution needs. Allocates nothing.
  void assemble(const std::vector<Eigen::Vector4d>* f, double w_norm, double w_rank, double w_norm_corner, double lambda,
                double cc_shift, double t_regularization, bool with_gradient);
  // The full step (4 per vertex) from its cc part.
  void back_substitute(const Eigen::VectorXd& delta_cc, Eigen::VectorXd& delta) const;

  const WaveProblem* problem_;
  int nv_ = 0;
  // Free t components per vertex (indices 1..3 of f), padded with 0.
  std::vector<std::array<int, 3>> t_comp_;
  std::vector<int> nt_;
  // Outgoing rows per source vertex (CSR): target, c~ = P^T c in the
  // source's gauge, the target's place in the source's star, and c~ on the
  // free t components (zero-padded).
  std::vector<int> row_start_, row_target_, row_local_;
  std::vector<Eigen::Vector4d> row_coeff_;
  std::vector<Eigen::Vector3d> row_t_;
  // Closed star per vertex (self first, then distinct targets) and the
  // position in S's values of each lower pair of it.
  std::vector<int> star_start_, star_;
  std::vector<int> pair_start_, pair_pos_;
  std::vector<int> diag_pos_;
  int max_star_ = 0;
  SparseMatrix s_;
  Eigen::VectorXd rhs_;
  // What does not depend on f, built once: the edge rows' part of S's values
  // (before eliminating t), of the cc diagonal, of A_tt (3x3, zero-padded)
  // and of B (3 x |star| per vertex, at 3 * star_start); the Marquardt floor.
  std::vector<double> edge_values_;
  std::vector<double> edge_cc_diag_;
  std::vector<Eigen::Matrix3d> edge_a_;
  std::vector<double> b_;
  double floor_ = 0;
  // Per vertex, from the last assembly: A_tt^{-1} (zero-padded), B's self
  // column (edge part plus the vertex terms), g_t, and the vertex terms' cc
  // diagonal; scratch for A^{-1} B and the cc gradient.
  std::vector<Eigen::Matrix3d> a_inv_;
  std::vector<Eigen::Vector3d> b_self_;
  std::vector<Eigen::Vector3d> g_t_;
  std::vector<double> vertex_cc_diag_;
  std::vector<Eigen::Vector3d> w_;
  Eigen::VectorXd g_cc_;
  SparseSolver solver_;
  bool analyzed_ = false;
};

}  // namespace wq::wave_detail
