// PBH tests (controllability, stabilisability, observability, detectability) on systems built
// by construction, a cross-check against a direct PBH rank evaluation, and the steady-state
// rank condition of theory.md C on the seed's example.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <limits>
#include <random>

#include "trackmpc/core.hpp"
#include "trackmpc/model.hpp"

using namespace trackmpc;
using namespace trackmpc::model;

namespace {

Matrix random_matrix(std::mt19937_64& rng, Index r, Index c) {
  std::normal_distribution<double> g(0.0, 1.0);
  Matrix M(r, c);
  for (Index j = 0; j < c; ++j)
    for (Index i = 0; i < r; ++i) M(i, j) = g(rng);
  return M;
}

// A, B in random coordinates with a controllable part (nc) and an uncontrollable part whose
// eigenvalues are `unc` (diagonal block).
std::pair<Matrix, Matrix> with_uncontrollable(std::mt19937_64& rng, Index nc, Index m,
                                              const Vector& unc) {
  const Index nu = unc.size(), n = nc + nu;
  Matrix Ab = Matrix::Zero(n, n);
  Ab.topLeftCorner(nc, nc) = random_matrix(rng, nc, nc);
  Ab.topRightCorner(nc, nu) = random_matrix(rng, nc, nu);
  Ab.bottomRightCorner(nu, nu) = unc.asDiagonal();
  Matrix Bb = Matrix::Zero(n, m);
  Bb.topRows(nc) = random_matrix(rng, nc, m);
  const Matrix T = random_matrix(rng, n, n) + 3.0 * Matrix::Identity(n, n);
  return {T * Ab * T.inverse(), T * Bb};
}

// Direct PBH: min over eigenvalues λ (|λ| ≥ threshold) of σ_min([A − λI, B]) relative.
bool pbh_direct(const Matrix& A, const Matrix& B, double threshold) {
  const Index n = A.rows();
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Matrix>(A, false).eigenvalues();
  for (Index i = 0; i < n; ++i) {
    if (std::abs(ev[i]) < threshold) continue;
    Eigen::MatrixXcd M(n, n + B.cols());
    M << A.cast<std::complex<double>>() - ev[i] * Eigen::MatrixXcd::Identity(n, n),
        B.cast<std::complex<double>>();
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(M);
    if (svd.singularValues()[n - 1] < 1e-8 * svd.singularValues()[0]) return false;
  }
  return true;
}

}  // namespace

TEST(Pbh, ByConstruction) {
  std::mt19937_64 rng(3);
  for (int c = 0; c < 200; ++c) {
    const Index nc = 1 + c % 4, m = 1 + c % 3;
    // An unstable uncontrollable mode: neither controllable nor stabilisable.
    auto [A1, B1] = with_uncontrollable(rng, nc, m, Vector::Constant(1, 1.5));
    EXPECT_FALSE(is_controllable(A1, B1)) << c;
    EXPECT_FALSE(is_stabilizable(A1, B1)) << c;
    const Eigen::VectorXcd modes = uncontrollable_modes(A1, B1);
    ASSERT_EQ(modes.size(), 1) << c;
    EXPECT_NEAR(modes[0].real(), 1.5, 1e-8);
    // Duality: (Aᵀ, Bᵀ) is then neither observable nor detectable.
    EXPECT_FALSE(is_observable(A1.transpose(), B1.transpose()));
    EXPECT_FALSE(is_detectable(A1.transpose(), B1.transpose()));
    // A stable uncontrollable mode: stabilisable but not controllable.
    auto [A2, B2] = with_uncontrollable(rng, nc, m, (Vector(2) << 0.5, -0.3).finished());
    EXPECT_FALSE(is_controllable(A2, B2)) << c;
    EXPECT_TRUE(is_stabilizable(A2, B2)) << c;
    EXPECT_TRUE(is_detectable(A2.transpose(), B2.transpose()));
    EXPECT_EQ(uncontrollable_modes(A2, B2).size(), 2);
    // A marginal uncontrollable mode (λ = −1) is not stabilisable.
    auto [A3, B3] = with_uncontrollable(rng, nc, m, Vector::Constant(1, -1.0));
    EXPECT_FALSE(is_stabilizable(A3, B3)) << c;
    // Generic random pairs are controllable, and the staircase agrees with direct PBH.
    const Index n = 1 + c % 6;
    const Matrix A = random_matrix(rng, n, n), B = random_matrix(rng, n, 1);
    EXPECT_TRUE(is_controllable(A, B)) << c;
    EXPECT_EQ(is_controllable(A, B), pbh_direct(A, B, 0.0));
    EXPECT_EQ(is_stabilizable(A1, B1), pbh_direct(A1, B1, 1.0));
    EXPECT_EQ(is_stabilizable(A2, B2), pbh_direct(A2, B2, 1.0));
  }
}

TEST(Pbh, RepeatedEigenvaluesAndJordanBlocks) {
  // A = I (repeated eigenvalue 1) with one input: one mode stays uncontrollable. A direct PBH
  // test needs the eigenvalue exactly; the staircase does not.
  const Matrix I2 = Matrix::Identity(2, 2);
  const Matrix b = (Matrix(2, 1) << 1, 0).finished();
  EXPECT_FALSE(is_controllable(I2, b));
  EXPECT_FALSE(is_stabilizable(I2, b));
  EXPECT_TRUE(is_stabilizable(0.9 * I2, b));
  // The double integrator (Jordan block) is controllable through its velocity, observable
  // through its position, and not through its velocity alone.
  const Matrix A = (Matrix(2, 2) << 1, 1, 0, 1).finished();
  EXPECT_TRUE(is_controllable(A, (Matrix(2, 1) << 0, 1).finished()));
  EXPECT_FALSE(is_controllable(A, (Matrix(2, 1) << 1, 0).finished()));
  EXPECT_TRUE(is_observable(A, (Matrix(1, 2) << 1, 0).finished()));
  EXPECT_FALSE(is_observable(A, (Matrix(1, 2) << 0, 1).finished()));
  EXPECT_FALSE(is_detectable(A, (Matrix(1, 2) << 0, 1).finished()));
  // A Jordan block of size 3 at λ = 1 plus an uncontrollable λ = 2, in random coordinates.
  std::mt19937_64 rng(11);
  Matrix Ab = Matrix::Zero(4, 4);
  Ab << 1, 1, 0, 0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 0, 2;
  const Matrix Bb = (Matrix(4, 1) << 0, 0, 1, 0).finished();
  const Matrix T = random_matrix(rng, 4, 4) + 4.0 * Matrix::Identity(4, 4);
  const Matrix Aj = T * Ab * T.inverse(), Bj = T * Bb;
  EXPECT_FALSE(is_stabilizable(Aj, Bj));
  const Eigen::VectorXcd modes = uncontrollable_modes(Aj, Bj);
  ASSERT_EQ(modes.size(), 1);
  EXPECT_NEAR(modes[0].real(), 2.0, 1e-8);
}

TEST(SteadyState, SeedExampleRankIsThree) {
  // theory.md B.1 / C: rank [I − A, −B; C, 0] = 3 = n + p for the seed's double integrator.
  const Matrix A = (Matrix(2, 2) << 1, 1, 0, 1).finished();
  const Matrix B = (Matrix(2, 2) << 0, 0.5, 1, 0.5).finished();
  const Matrix C = (Matrix(1, 2) << 1, 0).finished();
  EXPECT_EQ(steady_state_rank(A, B, C), 3);
  EXPECT_TRUE(every_output_reachable(A, B, C));
  // rank [A − I, B] = 2, so dim ker = n + m − 2 = 2 (theory.md A.1).
  Matrix AB(2, 4);
  AB << A - Matrix::Identity(2, 2), B;
  EXPECT_EQ(numerical_rank(AB), 2);
  // More outputs than inputs: p = 2 > m = 1 cannot be reachable for every output value.
  const Matrix b = (Matrix(2, 1) << 0, 1).finished();
  EXPECT_EQ(steady_state_rank(A, b, Matrix::Identity(2, 2)), 3);
  EXPECT_FALSE(every_output_reachable(A, b, Matrix::Identity(2, 2)));
  // An integrator observed only through its velocity: rank deficient (transmission zero at 1).
  EXPECT_FALSE(every_output_reachable(A, b, (Matrix(1, 2) << 0, 1).finished()));
  // A D term enters the bottom-right block.
  EXPECT_EQ(steady_state_rank(Matrix::Constant(1, 1, 0.5), Matrix::Zero(1, 1),
                              Matrix::Constant(1, 1, 1.0), Matrix::Constant(1, 1, 2.0)),
            2);
}

TEST(Structure, BadInput) {
  const Matrix A = Matrix::Identity(2, 2);
  try {
    is_stabilizable(A, Matrix(3, 1));
    FAIL();
  } catch (const DimensionError& e) {
    EXPECT_EQ(e.argument(), "B");
    EXPECT_NE(std::string(e.what()).find("got 3x1"), std::string::npos);
  }
  EXPECT_THROW(is_detectable(A, Matrix(1, 3)), DimensionError);
  EXPECT_THROW(is_controllable(Matrix(2, 3), Matrix(2, 1)), DimensionError);
  Matrix An = A;
  An(1, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(is_observable(An, Matrix(1, 2)), InvalidArgument);
  EXPECT_THROW(is_controllable(A, Matrix::Ones(2, 1), -1.0), InvalidArgument);
  EXPECT_THROW(steady_state_rank(A, Matrix::Ones(2, 1), Matrix::Ones(1, 2), Matrix(2, 2)),
               DimensionError);
}
