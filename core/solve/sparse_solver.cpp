#include "core/solve/sparse_solver.h"

#include <Eigen/SparseCholesky>
#ifdef WAVEQUAD_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif

#include "core/common/errors.h"

namespace wq {

struct SparseSolver::Impl {
#ifdef WAVEQUAD_HAVE_CHOLMOD
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> solver;
#else
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower> solver;
#endif
  bool analyzed = false;
};

SparseSolver::SparseSolver() : impl_(std::make_unique<Impl>()) {}
SparseSolver::~SparseSolver() = default;
SparseSolver::SparseSolver(SparseSolver&&) noexcept = default;
SparseSolver& SparseSolver::operator=(SparseSolver&&) noexcept = default;

void SparseSolver::analyze(const SparseMatrix& a) {
  impl_->solver.analyzePattern(a);
  impl_->analyzed = true;
}

void SparseSolver::factorize(const SparseMatrix& a, const std::string& what) {
  if (!impl_->analyzed) analyze(a);
  impl_->solver.factorize(a);
  if (impl_->solver.info() != Eigen::Success)
    throw NumericalFailure("sparse factorization failed for " + what + " (" +
                           std::to_string(a.rows()) + " unknowns): matrix not positive definite");
}

Eigen::VectorXd SparseSolver::solve(const Eigen::VectorXd& b) const {
  Eigen::VectorXd x = impl_->solver.solve(b);
  if (impl_->solver.info() != Eigen::Success) throw NumericalFailure("sparse solve failed");
  return x;
}

Eigen::MatrixXd SparseSolver::solve(const Eigen::MatrixXd& b) const {
  Eigen::MatrixXd x = impl_->solver.solve(b);
  if (impl_->solver.info() != Eigen::Success) throw NumericalFailure("sparse solve failed");
  return x;
}

const char* SparseSolver::backend() {
#ifdef WAVEQUAD_HAVE_CHOLMOD
  return "cholmod";
#else
  return "eigen-ldlt";
#endif
}

Eigen::VectorXd solve_spd(const SparseMatrix& a, const Eigen::VectorXd& b, const std::string& what) {
  SparseSolver s;
  s.factorize(a, what);
  return s.solve(b);
}

}  // namespace wq
