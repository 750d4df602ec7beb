// The sparse solvers against systems with known solutions.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/common/errors.h"
#include "core/solve/sparse_solver.h"

namespace wq {
namespace {

// 1D convection-diffusion, -u'' + c u' + u on n points: not symmetric for c != 0.
SparseMatrix convection_diffusion(int n, double c) {
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, 3.0);
    if (i > 0) t.emplace_back(i, i - 1, -1.0 - c);
    if (i + 1 < n) t.emplace_back(i, i + 1, -1.0 + c);
  }
  SparseMatrix a(n, n);
  a.setFromTriplets(t.begin(), t.end());
  return a;
}

TEST(SparseSolver, LuSolvesANonSymmetricSystemForEveryRightSide) {
  const int n = 2000;
  const SparseMatrix a = convection_diffusion(n, 0.7);
  ASSERT_GT((SparseMatrix(a.transpose()) - a).norm(), 1.0);  // really not symmetric
  Eigen::MatrixXd expected(n, 2);
  for (int i = 0; i < n; ++i) expected(i, 0) = std::sin(0.01 * i), expected(i, 1) = 1.0 + i % 7;
  const Eigen::MatrixXd b = a * expected;
  const Eigen::MatrixXd x = solve_lu(a, b, "test system");
  ASSERT_EQ(x.rows(), n);
  ASSERT_EQ(x.cols(), 2);
  EXPECT_LT((x - expected).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((a * x - b).norm() / b.norm(), 1e-12);
}

TEST(SparseSolver, LuOfASingularSystemThrowsNamingIt) {
  SparseMatrix a = convection_diffusion(50, 0.3);
  a.prune([](int row, int, double) { return row != 20; });  // an empty row
  try {
    solve_lu(a, Eigen::MatrixXd::Ones(50, 1), "the test system");
    FAIL() << "a singular system was solved";
  } catch (const NumericalFailure& e) {
    EXPECT_NE(std::string(e.what()).find("the test system"), std::string::npos) << e.what();
  }
}

TEST(SparseSolver, SpdSolvesALaplacianPlusMass) {
  const int n = 3000;
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, 2.5);
    if (i > 0) t.emplace_back(i, i - 1, -1.0);
    if (i + 1 < n) t.emplace_back(i, i + 1, -1.0);
  }
  SparseMatrix a(n, n);
  a.setFromTriplets(t.begin(), t.end());
  Eigen::VectorXd expected(n);
  for (int i = 0; i < n; ++i) expected[i] = std::cos(0.003 * i);
  const Eigen::VectorXd x = solve_spd(a, a * expected, "test system");
  EXPECT_LT((x - expected).cwiseAbs().maxCoeff(), 1e-10);
}

}  // namespace
}  // namespace wq
