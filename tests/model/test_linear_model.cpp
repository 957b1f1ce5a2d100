// LinearModel validation and zero-order-hold discretisation.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "trackmpc/core.hpp"
#include "trackmpc/model.hpp"

using namespace trackmpc;
using namespace trackmpc::model;

TEST(LinearModel, ShapesAndDefaults) {
  const Matrix A = (Matrix(2, 2) << 1, 1, 0, 1).finished();
  const Matrix B = (Matrix(2, 2) << 0, 0.5, 1, 0.5).finished();
  const Matrix C = (Matrix(1, 2) << 1, 0).finished();
  const LinearModel model(A, B, C);
  EXPECT_EQ(model.n(), 2);
  EXPECT_EQ(model.m(), 2);
  EXPECT_EQ(model.p(), 1);
  EXPECT_EQ(model.D().rows(), 1);
  EXPECT_EQ(model.D().cols(), 2);
  EXPECT_EQ(model.D().norm(), 0.0);
  EXPECT_EQ(model.sample_time(), 1.0);
  EXPECT_EQ(model.A(), A);
}

TEST(LinearModel, ErrorsNameTheMatrixAndShapes) {
  const Matrix A = Matrix::Identity(2, 2);
  try {
    LinearModel(A, Matrix::Ones(3, 1), Matrix::Ones(1, 2));
    FAIL();
  } catch (const DimensionError& e) {
    EXPECT_EQ(e.argument(), "B");
    EXPECT_STREQ(e.what(), "B: expected a 2xm matrix with 2 rows, got 3x1");
  }
  try {
    LinearModel(A, Matrix::Ones(2, 1), Matrix::Ones(1, 3));
    FAIL();
  } catch (const DimensionError& e) {
    EXPECT_EQ(e.argument(), "C");
    EXPECT_STREQ(e.what(), "C: expected a px2 matrix with 2 columns, got 1x3");
  }
  try {
    LinearModel(A, Matrix::Ones(2, 1), Matrix::Ones(1, 2), Matrix::Ones(2, 2));
    FAIL();
  } catch (const DimensionError& e) {
    EXPECT_EQ(e.argument(), "D");
    EXPECT_STREQ(e.what(), "D: expected a 1x1 matrix, got 2x2");
  }
  EXPECT_THROW(LinearModel(Matrix(2, 3), Matrix::Ones(2, 1), Matrix::Ones(1, 2)), DimensionError);
  EXPECT_THROW(LinearModel(Matrix(0, 0), Matrix(0, 1), Matrix(1, 0)), DimensionError);
  EXPECT_THROW(LinearModel(A, Matrix(2, 0), Matrix::Ones(1, 2)), DimensionError);
  Matrix Bn = Matrix::Ones(2, 1);
  Bn(1, 0) = std::numeric_limits<double>::quiet_NaN();
  try {
    LinearModel(A, Bn, Matrix::Ones(1, 2));
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "B");
    EXPECT_NE(std::string(e.what()).find("finite"), std::string::npos);
  }
  try {
    LinearModel(A, Matrix::Ones(2, 1), Matrix::Ones(1, 2), Matrix(), 0.0);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "sample_time");
  }
}

TEST(Zoh, DoubleIntegratorClosedForm) {
  // dx/dt = [[0,1],[0,0]] x + [0;1] u  ->  A = [[1,h],[0,1]], B = [h²/2; h].
  const Matrix Ac = (Matrix(2, 2) << 0, 1, 0, 0).finished();
  const Matrix Bc = (Matrix(2, 1) << 0, 1).finished();
  for (double h : {0.01, 0.1, 1.0, 3.0}) {
    const auto [A, B] = discretize_zoh(Ac, Bc, h);
    EXPECT_NEAR(A(0, 0), 1.0, 1e-14);
    EXPECT_NEAR(A(0, 1), h, 1e-14 * std::max(1.0, h));
    EXPECT_NEAR(A(1, 0), 0.0, 1e-14);
    EXPECT_NEAR(A(1, 1), 1.0, 1e-14);
    EXPECT_NEAR(B(0, 0), 0.5 * h * h, 1e-14 * std::max(1.0, h * h));
    EXPECT_NEAR(B(1, 0), h, 1e-14 * std::max(1.0, h));
  }
  const LinearModel model =
      LinearModel::from_continuous(Ac, Bc, (Matrix(1, 2) << 1, 0).finished(), Matrix(), 0.1);
  EXPECT_EQ(model.sample_time(), 0.1);
  EXPECT_NEAR(model.B()(0, 0), 0.005, 1e-15);
}

TEST(Zoh, AgainstTaylorSeries) {
  // A = Σ (Ac h)^k / k!, B = Σ Ac^k h^(k+1) / (k+1)! Bc, for random small ‖Ac h‖ (the series
  // converges fast there), 200 cases.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int c = 0; c < 200; ++c) {
    const Index n = 1 + c % 6, m = 1 + c % 3;
    Matrix Ac(n, n), Bc(n, m);
    for (Index i = 0; i < Ac.size(); ++i) Ac.data()[i] = g(rng);
    for (Index i = 0; i < Bc.size(); ++i) Bc.data()[i] = g(rng);
    const double h = 0.3 / std::max(1.0, Ac.norm());
    Matrix As = Matrix::Identity(n, n), Ssum = Matrix::Identity(n, n) * h;
    Matrix term = Matrix::Identity(n, n);
    for (int k = 1; k < 40; ++k) {
      term = term * Ac * (h / k);  // (Ac h)^k / k!
      As += term;
      Ssum += term * (h / (k + 1));  // Ac^k h^(k+1) / (k+1)!
    }
    const auto [A, B] = discretize_zoh(Ac, Bc, h);
    EXPECT_LT((A - As).norm(), 1e-13 * As.norm()) << c;
    EXPECT_LT((B - Ssum * Bc).norm(), 1e-13 * std::max(1.0, (Ssum * Bc).norm())) << c;
  }
}

TEST(Zoh, StableScalarAndBadInput) {
  // dx/dt = −a x + u: A = e^{−ah}, B = (1 − e^{−ah})/a.
  const double a = 2.5, h = 0.4;
  const auto [A, B] = discretize_zoh(Matrix::Constant(1, 1, -a), Matrix::Constant(1, 1, 1.0), h);
  EXPECT_NEAR(A(0, 0), std::exp(-a * h), 1e-15);
  EXPECT_NEAR(B(0, 0), (1 - std::exp(-a * h)) / a, 1e-15);
  EXPECT_THROW(discretize_zoh(Matrix::Identity(2, 2), Matrix::Ones(2, 1), -1.0), InvalidArgument);
  EXPECT_THROW(discretize_zoh(Matrix::Identity(2, 2), Matrix::Ones(2, 1),
                              std::numeric_limits<double>::quiet_NaN()),
               InvalidArgument);
  try {
    discretize_zoh(Matrix::Identity(2, 2), Matrix::Ones(3, 1), 0.1);
    FAIL();
  } catch (const DimensionError& e) {
    EXPECT_EQ(e.argument(), "Bc");
  }
}
