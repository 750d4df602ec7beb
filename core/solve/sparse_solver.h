#pragma once
// The sparse symmetric positive-definite solver every stage uses. With
// SuiteSparse: CHOLMOD's supernodal LLT for large systems and its
// simplicial LDLT below SparseSolverOptions::supernodal_min_size unknowns
// (on small, sparse factors the supernodes are too narrow for BLAS to pay);
// without it, Eigen's SimplicialLDLT. The pattern is analysed once;
// factorize() may be called per iteration with the same pattern
// (Gauss-Newton, inverse iteration).
#include <memory>
#include <string>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace wq {

using SparseMatrix = Eigen::SparseMatrix<double>;

enum class SparseBackend {
  Auto,               // by size, see supernodal_min_size
  CholmodSupernodal,  // falls back to EigenLdlt without SuiteSparse
  CholmodSimplicial,  // likewise
  EigenLdlt,
};

struct SparseSolverOptions {
  SparseBackend backend = SparseBackend::Auto;
  // Auto: supernodal from this many unknowns on, simplicial below. Measured
  // on the wave's two-ring Schur complement (tests/bench/bench_wave.cpp,
  // wave/factor/*): see the value's comment in sparse_solver.cpp.
  int supernodal_min_size = 0;
};

class SparseSolver {
 public:
  SparseSolver();
  explicit SparseSolver(const SparseSolverOptions& options);
  ~SparseSolver();
  SparseSolver(SparseSolver&&) noexcept;
  SparseSolver& operator=(SparseSolver&&) noexcept;

  // Symbolic analysis of A's pattern (A symmetric; both triangles or lower).
  // Picks the backend for A's size.
  void analyze(const SparseMatrix& a);
  // Numeric factorization; analyzes first if analyze() was not called.
  // Throws NumericalFailure naming `what` if A is not positive definite.
  void factorize(const SparseMatrix& a, const std::string& what = "system");
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const;
  // Which backends the build has: "cholmod" or "eigen-ldlt".
  static const char* backend();
  // Which one this solver runs since analyze(): "cholmod-supernodal",
  // "cholmod-simplicial" or "eigen-ldlt" ("" before).
  const char* active_backend() const;
  // The threshold Auto uses when supernodal_min_size is 0.
  static int default_supernodal_min_size();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Solves the square, not necessarily symmetric A X = B (one column per right
// side) by sparse LU: UMFPACK with SuiteSparse, else Eigen's SparseLU.
// Throws NumericalFailure naming `what` if A is singular or X not finite.
Eigen::MatrixXd solve_lu(const SparseMatrix& a, const Eigen::MatrixXd& b, const std::string& what = "system");

// Convenience: factorize and solve once.
Eigen::VectorXd solve_spd(const SparseMatrix& a, const Eigen::VectorXd& b,
                          const std::string& what = "system");

}  // namespace wq
