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
