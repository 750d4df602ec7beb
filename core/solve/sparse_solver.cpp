#include "core/solve/sparse_solver.h"

#include <dlfcn.h>

#include <mutex>

#include <Eigen/SparseCholesky>
#ifdef WAVEQUAD_HAVE_SUITESPARSE
#include <Eigen/CholmodSupport>
#include <Eigen/UmfPackSupport>
#else
#include <Eigen/SparseLU>
#endif

#include "core/common/errors.h"

namespace wq {

namespace {
// Auto's switch from CHOLMOD simplicial to supernodal, in unknowns. On the
// wave's two-ring systems supernodal is the fastest from 11K unknowns on
// (1.2x Eigen LDLT, 1.8x simplicial at 11K; 3.3x and 5x at 40K:
// tests/bench/bench_wave.cpp wave/factor/*), so only tiny systems, where a
// factorization takes about a millisecond either way, go simplicial.
constexpr int kSupernodalMinSize = 1000;

// CHOLMOD's BLAS and OpenMP loops run on the calling thread only: jobs run in
// parallel on the worker pool instead. OpenBLAS's own thread pool is shut
// down by its fork handler even while another thread is inside a BLAS call,
// which then waits forever (a server that forked a process while a worker
// factorized hung in exec_blas_async), and on 2 cores its threads made the
// wave's factorizations about 2x slower. CHOLMOD's supernodal loops ask
// OpenMP for 4 threads in the loop itself (num_threads), past any
// omp_set_num_threads; no active parallel level is what keeps them on the
// caller (fandisk at 2000 quads: the same mesh in 37.4 s instead of 45.4 s,
// 6.7 s of system time instead of 12.1 s). Looked up at run time because
// the BLAS behind libblas.so.3 is chosen by the system, and may not be
// OpenBLAS. Calls the library function `name(value)` if the process has it.
void call_if_present(const char* name, int value) {
  using SetInt = void (*)(int);
  if (auto set = reinterpret_cast<SetInt>(dlsym(RTLD_DEFAULT, name))) set(value);
}
// Before every analysis and factorization (the solves follow them on the
// same thread). Both settings are per process.
void keep_libraries_on_this_thread() {
  static std::once_flag once;
  std::call_once(once, [] {
    call_if_present("openblas_set_num_threads", 1);
    call_if_present("omp_set_max_active_levels", 0);
  });
}
// CHOLMOD by default orders with AMD and, when AMD's fill looks high, with
// METIS too, keeping the better. METIS randomizes from a process-wide state,
// so its ordering, CHOLMOD's pick and with them the last bits of every solve
// depended on what else the process had done: the same fandisk job gave 2057
// quads in a test's in-process server and 2027 alone, because the wave and
// the complex amplify last-bit differences. AMD alone has no state, so a
// request gives the same result in any process and beside any other job
// (fandisk at 2000 quads: 48.4 s against 50.5 s).
template <class Cholmod>
void order_with_amd_only(Cholmod& solver) {
  cholmod_common& c = solver.cholmod();
  c.nmethods = 1;
  c.method[0].ordering = CHOLMOD_AMD;
}
}  // namespace

struct SparseSolver::Impl {
  SparseSolverOptions options;
  SparseBackend active = SparseBackend::Auto;  // Auto = not analysed yet
#ifdef WAVEQUAD_HAVE_SUITESPARSE
  std::unique_ptr<Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>> supernodal;
  std::unique_ptr<Eigen::CholmodSimplicialLDLT<SparseMatrix, Eigen::Lower>> simplicial;
#endif
  std::unique_ptr<Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower>> ldlt;

  template <class F>
  decltype(auto) visit(F&& f) const {
#ifdef WAVEQUAD_HAVE_SUITESPARSE
    if (supernodal) return f(*supernodal);
    if (simplicial) return f(*simplicial);
#endif
    return f(*ldlt);
  }
};

SparseSolver::SparseSolver() : SparseSolver(SparseSolverOptions{}) {}
SparseSolver::SparseSolver(const SparseSolverOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
}
SparseSolver::~SparseSolver() = default;
SparseSolver::SparseSolver(SparseSolver&&) noexcept = default;
SparseSolver& SparseSolver::operator=(SparseSolver&&) noexcept = default;

int SparseSolver::default_supernodal_min_size() { return kSupernodalMinSize; }

void SparseSolver::analyze(const SparseMatrix& a) {
  keep_libraries_on_this_thread();
  Impl& m = *impl_;
  SparseBackend want = m.options.backend;
  if (want == SparseBackend::Auto) {
    const int threshold =
        m.options.supernodal_min_size > 0 ? m.options.supernodal_min_size : kSupernodalMinSize;
    want = a.rows() >= threshold ? SparseBackend::CholmodSupernodal : SparseBackend::CholmodSimplicial;
  }
#ifndef WAVEQUAD_HAVE_SUITESPARSE
  want = SparseBackend::EigenLdlt;
#endif
#ifdef WAVEQUAD_HAVE_SUITESPARSE
  m.supernodal.reset();
  m.simplicial.reset();
#endif
  m.ldlt.reset();
  switch (want) {
#ifdef WAVEQUAD_HAVE_SUITESPARSE
    case SparseBackend::CholmodSupernodal:
      m.supernodal = std::make_unique<Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>>();
      order_with_amd_only(*m.supernodal);
      m.supernodal->analyzePattern(a);
      break;
    case SparseBackend::CholmodSimplicial:
      m.simplicial = std::make_unique<Eigen::CholmodSimplicialLDLT<SparseMatrix, Eigen::Lower>>();
      order_with_amd_only(*m.simplicial);
      m.simplicial->analyzePattern(a);
      break;
#endif
    default:
      want = SparseBackend::EigenLdlt;
      m.ldlt = std::make_unique<Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower>>();
      m.ldlt->analyzePattern(a);
      break;
  }
  m.active = want;
}

void SparseSolver::factorize(const SparseMatrix& a, const std::string& what) {
  keep_libraries_on_this_thread();
  if (impl_->active == SparseBackend::Auto) analyze(a);
  const bool ok = impl_->visit([&](auto& s) {
    s.factorize(a);
    return s.info() == Eigen::Success;
  });
  if (!ok)
    throw NumericalFailure("sparse factorization failed for " + what + " (" +
                           std::to_string(a.rows()) + " unknowns): matrix not positive definite");
}

Eigen::VectorXd SparseSolver::solve(const Eigen::VectorXd& b) const {
  if (impl_->active == SparseBackend::Auto) throw NumericalFailure("sparse solve before factorization");
  return impl_->visit([&](auto& s) {
    Eigen::VectorXd x = s.solve(b);
    if (s.info() != Eigen::Success) throw NumericalFailure("sparse solve failed");
    return x;
  });
}

Eigen::MatrixXd SparseSolver::solve(const Eigen::MatrixXd& b) const {
  if (impl_->active == SparseBackend::Auto) throw NumericalFailure("sparse solve before factorization");
  return impl_->visit([&](auto& s) {
    Eigen::MatrixXd x = s.solve(b);
    if (s.info() != Eigen::Success) throw NumericalFailure("sparse solve failed");
    return x;
  });
}

const char* SparseSolver::backend() {
#ifdef WAVEQUAD_HAVE_SUITESPARSE
  return "cholmod";
#else
  return "eigen-ldlt";
#endif
}

const char* SparseSolver::active_backend() const {
  switch (impl_->active) {
    case SparseBackend::CholmodSupernodal: return "cholmod-supernodal";
    case SparseBackend::CholmodSimplicial: return "cholmod-simplicial";
    case SparseBackend::EigenLdlt: return "eigen-ldlt";
    default: return "";
  }
}

Eigen::MatrixXd solve_lu(const SparseMatrix& a, const Eigen::MatrixXd& b, const std::string& what) {
#ifdef WAVEQUAD_HAVE_SUITESPARSE
  Eigen::UmfPackLU<SparseMatrix> lu;
  // AMD, never METIS: as with CHOLMOD, a METIS ordering would make the
  // result depend on the process (see order_with_amd_only).
  lu.umfpackControl()(UMFPACK_ORDERING) = UMFPACK_ORDERING_AMD;
#else
  Eigen::SparseLU<SparseMatrix> lu;
#endif
  lu.compute(a);
  if (lu.info() != Eigen::Success) throw NumericalFailure(what + ": the matrix could not be factorized (singular)");
  Eigen::MatrixXd x = lu.solve(b);
  if (lu.info() != Eigen::Success || !x.allFinite()) throw NumericalFailure(what + ": the solve failed or is not finite");
  return x;
}

Eigen::VectorXd solve_spd(const SparseMatrix& a, const Eigen::VectorXd& b, const std::string& what) {
  SparseSolver s;
  s.factorize(a, what);
  return s.solve(b);
}

}  // namespace wq
