#pragma once
// Internal to core/wave: the machinery both wave energies share. Four
// unknowns per vertex, linear residual rows on edges (their normal matrix
// K_E is constant and built once), two nonlinear residuals per vertex whose
// Gauss-Newton blocks only touch the 4x4 diagonal, and Levenberg-Marquardt
// over the free components (constrained ones are eliminated: they are 0).
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/common/context.h"
#include "core/solve/sparse_solver.h"
#include "core/wave/wave.h"

namespace wq::wave_detail {

// Linear residual rows of one edge: r = a . x_v0 + b . x_v1.
struct EdgeRows {
  int per_edge = 0;
  std::vector<std::array<double, 8>> coeff;  // [edge * per_edge + row] = (a, b)
};

// Eq. 19's two rows per edge, with the matchings P_kappa applied.
EdgeRows wave_rows(const WaveProblem& problem);
// The PGP-style rows of the indirect method (4 per edge) on
// g = (cos theta, sin theta, cos phi, sin phi), with the matchings Q_kappa.
EdgeRows pgp_rows(const WaveProblem& problem);

// Free components per vertex (bit c set = component c is an unknown).
std::vector<uint8_t> wave_free_bits(const WaveProblem& problem);  // eqs. 20-21
std::vector<uint8_t> pgp_free_bits(const WaveProblem& problem);   // sin = 0 on features

class BlockSystem {
 public:
  BlockSystem(const WaveProblem& problem, EdgeRows rows, std::vector<uint8_t> free_bits);

  const WaveProblem& problem() const { return *problem_; }
  const EdgeRows& rows() const { return rows_; }
  int size() const { return num_free_; }
  // Column of component c of vertex v, -1 when eliminated.
  int column(int v, int c) const { return column_[4 * v + c]; }
  bool is_free(int v, int c) const { return (free_bits_[v] >> c) & 1; }
  // K_E = J_E^T J_E over the free components, lower triangle.
  const SparseMatrix& edge_matrix() const { return k_edge_; }
  // Index into edge_matrix().valuePtr() of entry (row comp r, col comp c) of
  // vertex v's diagonal block, r >= c, both free.
  int diagonal_entry(int v, int r, int c) const;

  Eigen::VectorXd gather(const std::vector<Eigen::Vector4d>& f) const;
  // Writes x into f; eliminated components become exactly 0.
  void scatter(const Eigen::VectorXd& x, std::vector<Eigen::Vector4d>& f) const;
  double edge_energy(const std::vector<Eigen::Vector4d>& f) const;

 private:
  const WaveProblem* problem_;
  EdgeRows rows_;
  std::vector<uint8_t> free_bits_;
  std::vector<int> column_;
  int num_free_ = 0;
  SparseMatrix k_edge_;
};

// The per-vertex nonlinear residuals: eq. 19's normalization and rank terms
// (direct), or the unit length of each angle pair (indirect).
enum class VertexTerms { NormAndRank, PairNorms };

struct VertexResidual {
  Eigen::Vector2d r;
  Eigen::Matrix<double, 2, 4> J;
};
VertexResidual vertex_residual(VertexTerms terms, const Eigen::Vector4d& f, double w_a,
                               double w_b);
double vertex_energy(VertexTerms terms, const std::vector<Eigen::Vector4d>& f, double w_a,
                     double w_b);

struct LmOutcome {
  int iterations = 0;  // steps solved
  int factorizations = 0;  // of those steps (fewer with factorization reuse)
  int accepted = 0;
  std::vector<double> energy;  // start and after every accepted step
  std::string stop_reason;
};

// The Levenberg-Marquardt accept/reject loop both systems share (ALGORITHM.md
// §5 "LM iteration" and "Stopping", plus the stall criterion of WaveOptions).
// `energy` evaluates the objective at a candidate f. `step` writes the
// damped Gauss-Newton step at f for damping lambda into delta (4 per vertex,
// 0 on eliminated components); `relinearize` is false after a rejected step,
// when f is unchanged and only lambda differs. f's eliminated components
// must already be 0. Progress is reported within [progress_from, progress_to].
using LmEnergy = std::function<double(const std::vector<Eigen::Vector4d>& f)>;
using LmStep = std::function<void(const std::vector<Eigen::Vector4d>& f, double lambda,
                                  bool relinearize, Eigen::VectorXd& delta)>;
// `extrema` (optional; needed by WaveOptions::structure_window) writes the
// PL extrema of cc at f as signed vertex numbers (+(v+1) maximum, -(v+1)
// minimum, increasing |.|) and returns the smallest |cc| among them.
using LmExtrema = std::function<double(const std::vector<Eigen::Vector4d>& f, std::vector<int>& out)>;
LmOutcome run_lm(std::vector<Eigen::Vector4d>& f, const WaveOptions& options, StageContext& ctx,
                 double progress_from, double progress_to, const LmEnergy& energy,
                 const LmStep& step, const LmExtrema& extrema = nullptr);

// The PL extrema of a vertex function under the total order (value, index)
// over the problem's edges, in LmExtrema's form; returns min |value| over
// them (infinity when there are none).
double pl_extrema(const WaveProblem& problem, const std::vector<double>& value, std::vector<int>& out);

// Minimizes edge rows + vertex terms over the free components of f in place.
// Progress is reported within [progress_from, progress_to].
LmOutcome minimize_lm(const BlockSystem& system, VertexTerms terms, double w_a, double w_b,
                      std::vector<Eigen::Vector4d>& f, const WaveOptions& options,
                      StageContext& ctx, double progress_from, double progress_to);

// Smallest eigenvector of K_E against M = diag(area) (x) I_4 by shifted
// inverse iteration, starting from g and writing it back. Returns the number
// of iterations.
int smallest_eigenvector(const BlockSystem& system, std::vector<Eigen::Vector4d>& g,
                         const WaveOptions& options, StageContext& ctx, double progress_from,
                         double progress_to);

}  // namespace wq::wave_detail
