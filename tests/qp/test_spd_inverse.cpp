// The dense solver's set-up kernels (src/qp/spd_inverse.hpp): H⁻¹ by the sweep and from the
// Cholesky factor by the triangular inverse and XᵀX (both recursive above order 32), and the banded
// products.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <vector>

#include "qp/qp_test_util.hpp"
#include "qp/spd_inverse.hpp"

using namespace trackmpc;
using qp::detail::RowGroup;

namespace {
// X = H⁻¹ exactly symmetric and accurate: an explicit inverse has ‖H X − I‖ = O(n·eps·κ(H))
// (Higham §14.1), and the reference inverse by substitutions on the identity must agree to the
// same order.
void expect_symmetric_accurate_inverse(const Matrix& H, const Matrix& X,
                                       const Eigen::LLT<Matrix>& llt, double condition) {
  const Index n = H.rows();
  EXPECT_EQ((X - X.transpose()).cwiseAbs().maxCoeff(), 0.0) << "n = " << n;
  const double bound = 50.0 * static_cast<double>(n) * 2.2e-16 * condition;
  const Matrix residual = H * X - Matrix::Identity(n, n);
  EXPECT_LT(residual.cwiseAbs().maxCoeff(), bound) << "n = " << n << ", κ = " << condition;
  const Matrix reference = llt.solve(Matrix::Identity(n, n));
  EXPECT_LT((X - reference).cwiseAbs().maxCoeff() / reference.cwiseAbs().maxCoeff(), bound)
      << "n = " << n << ", κ = " << condition;
}
}  // namespace

TEST(SpdInverse, InverseOfTheFactorIsSymmetricAndAccurate) {
  for (Index n : {1, 2, 5, 31, 32, 33, 64, 97, 150, 257}) {
    for (double condition : {1.0, 1e4, 1e8}) {
      qp::test::Rng rng(static_cast<unsigned>(n));
      const Matrix H = qp::test::random_spd(rng, n, condition);
      Eigen::LLT<Matrix> llt(H);
      ASSERT_EQ(llt.info(), Eigen::Success);
      Matrix X = llt.matrixL();
      X.triangularView<Eigen::StrictlyUpper>().setConstant(123.0);  // must be ignored
      qp::detail::spd_inverse_from_factor(X);
      expect_symmetric_accurate_inverse(H, X, llt, condition);
    }
  }
}

// The sweep (no factor): the same accuracy bounds as the factor's route, exactly symmetric,
// Cholesky's pivots (D_kk = L_kk²), and a pivot <= 0 or NaN reported instead of an inverse.
TEST(SpdInverse, SweepIsSymmetricAccurateAndRejectsIndefiniteMatrices) {
  // Every padded width (8, 16, ..., 48) at and just past its end, and the in-place sweep above.
  for (Index n : {1, 2, 5, 8, 9, 10, 16, 17, 24, 25, 32, 33, 40, 41, 48, 49, 64}) {
    for (double condition : {1.0, 1e4, 1e8}) {
      qp::test::Rng rng(static_cast<unsigned>(n) + 7u);
      const Matrix H = qp::test::random_spd(rng, n, condition);
      Eigen::LLT<Matrix> llt(H);
      ASSERT_EQ(llt.info(), Eigen::Success);
      Matrix X = H;
      std::vector<double> scratch(static_cast<std::size_t>(n));
      double min_pivot = 0.0;
      ASSERT_TRUE(qp::detail::spd_inverse_by_sweep(X, scratch.data(), min_pivot));
      expect_symmetric_accurate_inverse(H, X, llt, condition);
      const double cholesky_pivot = Matrix(llt.matrixL()).diagonal().array().square().minCoeff();
      EXPECT_NEAR(min_pivot, cholesky_pivot, 1e-10 * cholesky_pivot * condition) << "n = " << n;
    }
  }
  std::vector<double> scratch(3);
  double min_pivot = 0.0;
  Matrix indefinite(3, 3);
  indefinite << 2, 1, 0, 1, 2, 3, 0, 3, 1;  // the third pivot is 1 − 9/1.5 < 0
  EXPECT_FALSE(qp::detail::spd_inverse_by_sweep(indefinite, scratch.data(), min_pivot));
  Matrix singular = Matrix::Ones(3, 3);  // second pivot exactly 0
  EXPECT_FALSE(qp::detail::spd_inverse_by_sweep(singular, scratch.data(), min_pivot));
  Matrix nan = Matrix::Identity(3, 3);
  nan(1, 1) = std::nan("");
  EXPECT_FALSE(qp::detail::spd_inverse_by_sweep(nan, scratch.data(), min_pivot));
  // An off-diagonal entry whose scaled column entry underflows (1e-300/√1e300): still exactly
  // symmetric, through the padded sweep (n = 3) and the in-place one (n = 50).
  for (Index n : {3, 50}) {
    Matrix tiny = Matrix::Identity(n, n);
    tiny(0, 0) = 1e300;
    tiny(1, 0) = tiny(0, 1) = 1e-300;
    std::vector<double> tiny_scratch(static_cast<std::size_t>(n));
    ASSERT_TRUE(qp::detail::spd_inverse_by_sweep(tiny, tiny_scratch.data(), min_pivot));
    EXPECT_EQ((tiny - tiny.transpose()).cwiseAbs().maxCoeff(), 0.0) << "n = " << n;
    EXPECT_DOUBLE_EQ(tiny(0, 0), 1.0 / 1e300) << "n = " << n;
  }
  // The same through the in-place sweep above order 48: a last pivot < 0, then a NaN one.
  std::vector<double> long_scratch(50);
  Matrix large = Matrix::Identity(50, 50);
  large(49, 49) = -1.0;
  EXPECT_FALSE(qp::detail::spd_inverse_by_sweep(large, long_scratch.data(), min_pivot));
  large = Matrix::Identity(50, 50);
  large(20, 20) = std::nan("");
  EXPECT_FALSE(qp::detail::spd_inverse_by_sweep(large, long_scratch.data(), min_pivot));
}

// The small set-up's kernels: X = [H⁻¹Aᵀ H⁻¹] and the Gram block A H⁻¹Aᵀ, for every padded
// width of H's order and of A's row count at and just past its end, A with zeros (condensed
// rows are sparse) and an all-zero row. H⁻¹ exactly symmetric and accurate as the sweep's; the
// products within the rounding bound of products with the reference inverse; the Gram block's
// lower triangle written and nothing above it.
TEST(SpdInverse, PaddedKernelsGiveTheInverseItsProductAndTheGramBlock) {
  for (Index n : {1, 3, 8, 9, 16, 17, 24, 25, 32, 33, 40, 41, 48}) {
    for (Index rows : {0, 1, 8, 9, 24, 32, 33, 41, 48, 56, 57, 64}) {
      const double condition = 1e4;
      qp::test::Rng rng(static_cast<unsigned>(100 * n + rows));
      const Matrix H = qp::test::random_spd(rng, n, condition);
      RowMatrix A = RowMatrix::Zero(rows, n);
      for (Index i = 0; i + 1 < rows; ++i) {
        for (Index k = 0; k < n; ++k) A(i, k) = rng.uniform() < 0.0 ? 0.0 : rng.normal();
      }
      Eigen::LLT<Matrix> llt(H);
      ASSERT_EQ(llt.info(), Eigen::Success);
      Matrix X = Matrix::Constant(n, rows + n, 7.0);
      double min_pivot = 0.0;
      ASSERT_TRUE(qp::detail::inverse_times_rows(H, A, X, min_pivot));
      const Matrix inverse = X.rightCols(n);
      expect_symmetric_accurate_inverse(H, inverse, llt, condition);
      const Matrix reference = llt.solve(Matrix::Identity(n, n));
      const double a_max = rows > 0 ? A.cwiseAbs().maxCoeff() : 0.0;
      const double scale = reference.cwiseAbs().maxCoeff() * std::max(1.0, a_max);
      const double bound = 50.0 * static_cast<double>(n) * 2.2e-16 * condition * scale;
      if (rows > 0) {
        const Matrix product = reference * A.transpose();
        EXPECT_LT((X.leftCols(rows) - product).cwiseAbs().maxCoeff(), bound)
            << "n = " << n << ", rows = " << rows;
        EXPECT_EQ(X.leftCols(rows).col(rows - 1).cwiseAbs().maxCoeff(), 0.0);  // zero row
      }
      Matrix G = Matrix::Constant(rows + n, rows + n, 5.0);
      qp::detail::gram_block_lower(A, X, G);
      const Matrix gram = A * X.leftCols(rows);
      for (Index j = 0; j < rows + n; ++j) {
        for (Index i = 0; i < rows + n; ++i) {
          if (i < rows && j <= i) {
            EXPECT_NEAR(G(i, j), gram(i, j), 1e-12 * std::max(1.0, gram.cwiseAbs().maxCoeff()))
                << "n = " << n << ", rows = " << rows << ", (" << i << ", " << j << ")";
          } else {
            ASSERT_EQ(G(i, j), 5.0) << "written outside the lower block: (" << i << ", " << j
                                    << "), n = " << n << ", rows = " << rows;
          }
        }
      }
    }
  }
  // A pivot that is not positive is reported, as by the sweep.
  Matrix indefinite(3, 3);
  indefinite << 2, 1, 0, 1, 2, 3, 0, 3, 1;
  const RowMatrix A = RowMatrix::Ones(2, 3);
  Matrix X(3, 5);
  double min_pivot = 0.0;
  EXPECT_FALSE(qp::detail::inverse_times_rows(indefinite, A, X, min_pivot));
}

TEST(SpdInverse, BandGroupsCoverEveryRowOnceWithinAQuarterMoreWork) {
  // Rows of a condensed problem: stage k's three rows span columns [0, 4(k+1)), then rows with
  // unrelated bands and an all-zero row.
  std::vector<Index> begin, end;
  for (Index k = 0; k < 10; ++k) {
    for (int r = 0; r < 3; ++r) {
      begin.push_back(0);
      end.push_back(4 * (k + 1));
    }
  }
  begin.insert(begin.end(), {30, 2, 5, 5});
  end.insert(end.end(), {40, 3, 5, 40});
  const std::vector<RowGroup> groups =
      qp::detail::band_groups(begin.data(), end.data(), static_cast<Index>(begin.size()));
  Index next = 0;
  for (const RowGroup& g : groups) {
    EXPECT_EQ(g.row, next);
    ASSERT_GE(g.count, 1);
    Index own = 0;
    for (Index r = g.row; r < g.row + g.count; ++r) {
      EXPECT_LE(g.begin, begin[static_cast<std::size_t>(r)]);
      EXPECT_GE(g.end, end[static_cast<std::size_t>(r)]);
      own += end[static_cast<std::size_t>(r)] - begin[static_cast<std::size_t>(r)];
    }
    EXPECT_LE(4 * (g.end - g.begin) * g.count, 5 * own);
    next = g.row + g.count;
  }
  EXPECT_EQ(next, static_cast<Index>(begin.size()));
  EXPECT_LT(groups.size(), begin.size());  // stages were merged
}

TEST(SpdInverse, BandedProductEqualsTheDenseOne) {
  const Index n = 48, m = 40;
  qp::test::Rng rng(7);
  const Matrix S = qp::test::random_spd(rng, n, 1e3);
  RowMatrix A = RowMatrix::Zero(m, n);
  std::vector<Index> begin(m), end(m);
  for (Index i = 0; i < m; ++i) {
    const Index b = (i % 7 == 6) ? n : (i / 4) % 5, e = (i % 7 == 6) ? n : std::min(n, 6 + i);
    for (Index j = b; j < e; ++j) A(i, j) = rng.uniform();
    begin[static_cast<std::size_t>(i)] = b;
    end[static_cast<std::size_t>(i)] = e;
  }
  const std::vector<RowGroup> groups =
      qp::detail::band_groups(begin.data(), end.data(), static_cast<Index>(begin.size()));
  Matrix M(n, m);
  qp::detail::times_banded_transpose(S, A, groups, M);
  const Matrix M_ref = S * A.transpose();
  EXPECT_LT((M - M_ref).cwiseAbs().maxCoeff(), 1e-12 * M_ref.cwiseAbs().maxCoeff());
}
