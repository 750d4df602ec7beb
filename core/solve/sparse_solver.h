#pragma once
// The sparse symmetric positive-definite solver every stage uses: CHOLMOD's
// supernodal LLT when the build found SuiteSparse, Eigen's SimplicialLDLT
// otherwise. The pattern is analysed once; factorize() may be called per
// iteration with the same pattern (Gauss-Newton, inverse iteration).
#include <memory>
#include <string>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace wq {

using SparseMatrix = Eigen::SparseMatrix<double>;

class SparseSolver {
 public:
  SparseSolver();
  ~SparseSolver();
  SparseSolver(SparseSolver&&) noexcept;
  SparseSolver& operator=(SparseSolver&&) noexcept;

  // Symbolic analysis of A's pattern (A symmetric; both triangles or lower).
  void analyze(const SparseMatrix& a);
  // Numeric factorization; analyzes first if analyze() was not called.
  // Throws NumericalFailure naming `what` if A is not positive definite.
  void factorize(const SparseMatrix& a, const std::string& what = "system");
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const;
  // Which backend runs: "cholmod" or "eigen-ldlt".
  static const char* backend();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Convenience: factorize and solve once.
Eigen::VectorXd solve_spd(const SparseMatrix& a, const Eigen::VectorXd& b,
                          const std::string& what = "system");

}  // namespace wq
