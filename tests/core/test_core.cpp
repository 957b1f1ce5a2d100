#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "support/alloc_counter.hpp"
#include "trackmpc/core.hpp"

using namespace trackmpc;

TEST(Core, StatusNames) {
  EXPECT_STREQ(to_string(Status::Optimal), "optimal");
  EXPECT_STREQ(to_string(Status::PrimalInfeasible), "primal infeasible");
  EXPECT_TRUE(is_success(Status::Ok));
  EXPECT_FALSE(is_success(Status::MaxIterations));
}

TEST(Core, ShapeErrorNamesArgument) {
  Matrix A(2, 3);
  A.setZero();
  try {
    check_shape(A, 2, 2, "A");
    FAIL() << "no exception";
  } catch (const DimensionError& e) {
    EXPECT_EQ(e.argument(), "A");
    EXPECT_NE(std::string(e.what()).find("expected a 2x2 matrix, got 2x3"), std::string::npos);
  }
}

// check_positive_semidefinite() proves most matrices by a shifted Cholesky factorisation and
// decides the rest by the eigenvalues: the accepted set is the eigenvalue test's, λ_min >=
// −1e-10·max(1, max |λ|), on both sides of the threshold and for singular matrices.
TEST(Core, SemidefinitenessAtTheTolerance) {
  // Q = V diag(λ) Vᵀ with a fixed orthogonal V (a rotation in the (0, 2) plane and one in (1, 3)).
  auto with_eigenvalues = [](double l0, double l1, double l2, double l3) {
    Matrix V = Matrix::Identity(4, 4);
    const double c = std::cos(0.7), s = std::sin(0.7);
    V(0, 0) = c, V(0, 2) = -s, V(2, 0) = s, V(2, 2) = c;
    V(1, 1) = s, V(1, 3) = c, V(3, 1) = -c, V(3, 3) = s;
    Vector l(4);
    l << l0, l1, l2, l3;
    Matrix M = V * l.asDiagonal() * V.transpose();
    return Matrix(0.5 * (M + M.transpose()));
  };
  EXPECT_NO_THROW(check_positive_semidefinite(with_eigenvalues(3, 1, 0, 0), "M"));  // singular
  EXPECT_NO_THROW(check_positive_semidefinite(with_eigenvalues(100, 1, 2, -1e-12 * 100), "M"));
  EXPECT_NO_THROW(check_positive_semidefinite(with_eigenvalues(100, 1, 2, -0.9e-10 * 100), "M"));
  EXPECT_THROW(check_positive_semidefinite(with_eigenvalues(100, 1, 2, -1.1e-10 * 100), "M"),
               InvalidArgument);
  EXPECT_THROW(check_positive_semidefinite(with_eigenvalues(1, 1, 1, -1e-3), "M"), InvalidArgument);
  EXPECT_THROW(check_positive_semidefinite(with_eigenvalues(-1, 1, 1, 1), "M"), InvalidArgument);
  // Beyond the size of the Cholesky proof (n(n + 1)·eps > ¼·tol) the eigenvalues decide.
  Matrix big = Matrix::Identity(400, 400);
  big(399, 399) = -0.5e-10;
  EXPECT_NO_THROW(check_positive_semidefinite(big, "big"));
  big(399, 399) = -1e-6;
  EXPECT_THROW(check_positive_semidefinite(big, "big"), InvalidArgument);
}

TEST(Core, FiniteAndDefiniteness) {
  Matrix Q = Matrix::Identity(2, 2);
  EXPECT_NO_THROW(check_positive_definite(Q, "Q"));
  Q(1, 1) = -1;
  EXPECT_THROW(check_positive_definite(Q, "Q"), InvalidArgument);
  EXPECT_NO_THROW(check_positive_semidefinite(Matrix::Zero(2, 2), "S"));
  Q(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(check_finite(Q, "Q"), InvalidArgument);
  Matrix N(2, 2);
  N << 1, 2, 0, 1;
  EXPECT_THROW(check_symmetric(N, "N"), InvalidArgument);
  EXPECT_THROW(check_positive(0.0, "T"), InvalidArgument);
  Vector lo(2), hi(2);
  lo << 0, 1;
  hi << 1, 0;
  EXPECT_THROW(check_bounds(lo, hi, "x_bounds"), InvalidArgument);
}

// The vector escapes through a volatile pointer: clang may otherwise elide a new/delete pair
// that nothing observes (allowed since C++14), and the counter would see nothing to count.
std::vector<int>* volatile g_escaped_vector = nullptr;

// 0 x 0 matrices (a stage without states or inputs) are symmetric and definite; the
// symmetry test used to take maxCoeff() of nothing (undefined; a crash in OcpQp::validate()).
TEST(Core, EmptyMatricesPassTheMatrixChecks) {
  const Matrix empty(0, 0);
  EXPECT_NO_THROW(check_symmetric(empty, "M"));
  EXPECT_NO_THROW(check_positive_semidefinite(empty, "M"));
  EXPECT_NO_THROW(check_positive_definite(empty, "M"));
  Matrix asym(2, 2);
  asym << 1.0, 2.0, 0.0, 1.0;
  EXPECT_THROW(check_symmetric(asym, "M"), InvalidArgument);
}

TEST(Core, AllocationCounterCounts) {
  test::AllocationCounter c;
  std::vector<int> v(10);
  g_escaped_vector = &v;
  EXPECT_GE(c.count(), 1u);
  test::AllocationCounter c2;
  v[3] = 4;
  EXPECT_EQ(c2.count(), 0u);
  g_escaped_vector = nullptr;
}

// Eigen allocates through malloc (Eigen::internal::aligned_malloc), not operator new: the
// counter must see it, or every zero-allocation test of a real-time path would be vacuous.
Eigen::VectorXd* g_escaped_eigen = nullptr;
TEST(Core, AllocationCounterCountsEigenMalloc) {
  test::AllocationCounter c;
  Eigen::VectorXd v(1000);
  g_escaped_eigen = &v;
  v.setZero();
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "under AddressSanitizer only operator new is counted";
#endif
  EXPECT_GE(c.count(), 1u);
  g_escaped_eigen = nullptr;
}
