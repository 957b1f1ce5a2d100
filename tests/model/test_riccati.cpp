// DARE / LQR / Lyapunov: the seed's published numbers (theory.md B.2), random property tests
// (residuals, optimality against perturbed gains, cross-checks with a Kronecker solve and a
// Riccati value iteration), and bad input.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <random>

#include "trackmpc/core.hpp"
#include "trackmpc/model.hpp"

using namespace trackmpc;
using namespace trackmpc::model;

namespace {

Matrix seed_A() {
  return (Matrix(2, 2) << 1, 1, 0, 1).finished();
}
Matrix seed_B() {
  return (Matrix(2, 2) << 0, 0.5, 1, 0.5).finished();
}

Matrix random_matrix(std::mt19937_64& rng, Index r, Index c) {
  std::normal_distribution<double> g(0.0, 1.0);
  Matrix M(r, c);
  for (Index j = 0; j < c; ++j)
    for (Index i = 0; i < r; ++i) M(i, j) = g(rng);
  return M;
}

// A random matrix scaled to spectral radius rho.
Matrix random_with_radius(std::mt19937_64& rng, Index n, double rho) {
  Matrix A = random_matrix(rng, n, n);
  const double r = spectral_radius(A);
  return r > 0 ? Matrix(A * (rho / r)) : A;
}

Matrix random_spd(std::mt19937_64& rng, Index n, double shift) {
  const Matrix M = random_matrix(rng, n, n);
  return M * M.transpose() / double(n) + shift * Matrix::Identity(n, n);
}

// Independent reference: vec(P) from (I − Aᵀ⊗Aᵀ) vec(P) = vec(Q).
Matrix kronecker_lyapunov(const Matrix& A, const Matrix& Q) {
  const Index n = A.rows();
  Matrix K = Matrix::Identity(n * n, n * n);
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) K.block(i * n, j * n, n, n) -= A(j, i) * A.transpose();
  const Vector q = Eigen::Map<const Vector>(Q.data(), n * n);
  const Vector p = K.fullPivLu().solve(q);
  return Eigen::Map<const Matrix>(p.data(), n, n);
}

double lyap_residual(const Matrix& A, const Matrix& Q, const Matrix& P) {
  return (A.transpose() * P * A - P + Q).norm() / std::max(1.0, P.norm() + Q.norm());
}

}  // namespace

TEST(Lqr, SeedDoubleIntegratorMatchesTheoryB2) {
  // theory.md B.2: Q = R = I on the seed's double integrator.
  const LqrResult r = lqr(seed_A(), seed_B(), Matrix::Identity(2, 2), Matrix::Identity(2, 2));
  const Matrix K_pub =
      (Matrix(2, 2) << -0.0037158240, -0.5849985932, -0.5919207731, -0.8844200697).finished();
  const Matrix P_pub =
      (Matrix(2, 2) << 2.1801257223, 1.1838415463, 1.1838415463, 2.7688401395).finished();
  EXPECT_LT((r.K - K_pub).cwiseAbs().maxCoeff(), 1e-9) << r.K;
  EXPECT_LT((r.P - P_pub).cwiseAbs().maxCoeff(), 1e-9) << r.P;
  ASSERT_EQ(r.closed_loop_eigenvalues.size(), 2);
  for (Index i = 0; i < 2; ++i) {
    EXPECT_NEAR(r.closed_loop_eigenvalues[i].real(), 0.3384154927, 1e-9);
    EXPECT_NEAR(std::abs(r.closed_loop_eigenvalues[i].imag()), 0.1829627977, 1e-9);
  }
  EXPECT_LT(dare_residual(seed_A(), seed_B(), Matrix::Identity(2, 2), Matrix::Identity(2, 2), r.P),
            1e-14);
  // theory.md A.2: P solves the closed-loop Lyapunov equation with Q + KᵀRK.
  const Matrix Acl = seed_A() + seed_B() * r.K;
  const Matrix P2 = solve_discrete_lyapunov(Acl, Matrix::Identity(2, 2) + r.K.transpose() * r.K);
  EXPECT_LT((P2 - r.P).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Lqr, RandomStabilisableSystemsResidualAndOptimality) {
  std::mt19937_64 rng(20261214);
  std::uniform_int_distribution<int> nd(1, 8), md(1, 4);
  std::uniform_real_distribution<double> rhod(0.3, 1.6);
  int checked = 0;
  for (int c = 0; c < 300; ++c) {
    const Index n = nd(rng), m = md(rng);
    const Matrix A = random_with_radius(rng, n, rhod(rng));
    const Matrix B = random_matrix(rng, n, m);
    // Q: full rank in half of the cases, rank-deficient (but detectable generically) otherwise.
    Matrix Q;
    if (c % 2 == 0) {
      Q = random_spd(rng, n, 0.01);
    } else {
      const Matrix Cq = random_matrix(rng, std::max<Index>(1, n / 2), n);
      Q = Cq.transpose() * Cq;
    }
    const Matrix R = random_spd(rng, m, 0.1);
    if (!is_stabilizable(A, B)) continue;
    const LqrResult r = lqr(A, B, Q, R);
    ++checked;
    EXPECT_LT(dare_residual(A, B, Q, R, r.P), 1e-10) << "case " << c;
    EXPECT_LT(r.closed_loop_eigenvalues.cwiseAbs().maxCoeff(), 1.0);
    EXPECT_LT((r.P - r.P.transpose()).norm(), 1e-12 * std::max(1.0, r.P.norm()));
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix>(r.P).eigenvalues().minCoeff(),
              -1e-9 * std::max(1.0, r.P.norm()));
    // Optimality: every other stabilising gain K' has a cost matrix P' ⪰ P.
    const Matrix Kp = r.K + 1e-2 * random_matrix(rng, m, n);
    const Matrix Aclp = A + B * Kp;
    if (is_schur(Aclp, 1e-3)) {
      const Matrix Pp = solve_discrete_lyapunov(Aclp, Q + Kp.transpose() * R * Kp);
      const double lo = Eigen::SelfAdjointEigenSolver<Matrix>(Pp - r.P).eigenvalues().minCoeff();
      EXPECT_GT(lo, -1e-9 * std::max(1.0, r.P.norm())) << "case " << c;
    }
  }
  EXPECT_GT(checked, 250);
}

TEST(Lqr, StabilisableButUncontrollableAndValueIterationCrossCheck) {
  // (A, B) with a stable uncontrollable block, in random coordinates.
  std::mt19937_64 rng(7);
  for (int c = 0; c < 100; ++c) {
    const Index nc = 1 + c % 4, nu = 1 + c % 2, n = nc + nu, m = 1 + c % 2;
    Matrix Ab = Matrix::Zero(n, n);
    Ab.topLeftCorner(nc, nc) = random_with_radius(rng, nc, 1.3);
    Ab.topRightCorner(nc, nu) = random_matrix(rng, nc, nu);
    Ab.bottomRightCorner(nu, nu) = random_with_radius(rng, nu, 0.8);
    Matrix Bb = Matrix::Zero(n, m);
    Bb.topRows(nc) = random_matrix(rng, nc, m);
    // Well-conditioned random coordinates: orthogonal times a diagonal scaling in [0.5, 2].
    const Matrix O = Eigen::HouseholderQR<Matrix>(random_matrix(rng, n, n)).householderQ();
    std::uniform_real_distribution<double> scale(0.5, 2.0);
    Vector sc(n);
    for (Index i = 0; i < n; ++i) sc[i] = scale(rng);
    const Matrix T = O * sc.asDiagonal();
    const Matrix A = T * Ab * T.inverse();
    const Matrix B = T * Bb;
    ASSERT_FALSE(is_controllable(A, B)) << c;
    ASSERT_TRUE(is_stabilizable(A, B)) << c;
    const Matrix Q = Matrix::Identity(n, n), R = Matrix::Identity(m, m);
    const LqrResult r = lqr(A, B, Q, R);
    EXPECT_LT(dare_residual(A, B, Q, R, r.P), 1e-10);
    // Riccati value iteration from P = 0 converges to the stabilising solution: a different
    // algorithm for the same answer.
    Matrix P = Matrix::Zero(n, n);
    for (int k = 0; k < 200000; ++k) {
      const Matrix S = R + B.transpose() * P * B;
      Matrix Pn =
          A.transpose() * P * A - A.transpose() * P * B * S.ldlt().solve(B.transpose() * P * A) + Q;
      Pn = 0.5 * (Pn + Pn.transpose());
      const double change = (Pn - P).norm();
      P = Pn;
      if (change < 1e-14 * P.norm()) break;
    }
    EXPECT_LT((P - r.P).norm(), 1e-8 * std::max(1.0, r.P.norm())) << c;
  }
}

TEST(Lqr, NearlyMarginalClosedLoop) {
  // A slightly unstable, weakly weighted scalar system: the closed loop pole is close to the
  // unit circle, which slows doubling-free methods. Compare with the closed-form scalar DARE:
  // b²p² + (r − a²r − qb²)p − qr = 0, whose positive root is the stabilising solution.
  const double a = 1.0001, b = 1.0, q = 1e-6, rr = 1.0;
  const Matrix A = Matrix::Constant(1, 1, a), B = Matrix::Constant(1, 1, b);
  const Matrix Q = Matrix::Constant(1, 1, q), R = Matrix::Constant(1, 1, rr);
  const LqrResult r = lqr(A, B, Q, R);
  const double c2 = b * b, c1 = rr - a * a * rr - q * b * b, c0 = -q * rr;
  const double p = (-c1 + std::sqrt(c1 * c1 - 4 * c2 * c0)) / (2 * c2);
  EXPECT_NEAR(r.P(0, 0), p, 1e-10 * p);
  EXPECT_LT(std::abs(r.closed_loop_eigenvalues[0]), 1.0);
}

TEST(Lyapunov, RandomSchurMatricesAgainstKronecker) {
  std::mt19937_64 rng(99);
  std::uniform_int_distribution<int> nd(1, 9);
  std::uniform_real_distribution<double> rhod(0.0, 0.995);
  for (int c = 0; c < 300; ++c) {
    const Index n = nd(rng);
    const Matrix A = random_with_radius(rng, n, rhod(rng));
    const Matrix Q = (c % 3 == 0) ? random_matrix(rng, n, n) : random_spd(rng, n, 0.0);
    const Matrix P = solve_discrete_lyapunov(A, Q);
    EXPECT_LT(lyap_residual(A, Q, P), 1e-12) << "case " << c;
    const Matrix Pk = kronecker_lyapunov(A, Q);
    EXPECT_LT((P - Pk).norm(), 1e-8 * std::max(1.0, Pk.norm())) << "case " << c;
  }
}

TEST(Lyapunov, ComplexAndRepeatedEigenvalues) {
  // A rotation scaled by 0.9 (complex pair) and a Jordan block (defective).
  Matrix A(4, 4);
  A << 0.9 * std::cos(1.0), -0.9 * std::sin(1.0), 0, 0, 0.9 * std::sin(1.0), 0.9 * std::cos(1.0), 0,
      0, 0, 0, 0.5, 1, 0, 0, 0, 0.5;
  const Matrix Q = Matrix::Identity(4, 4);
  const Matrix P = solve_discrete_lyapunov(A, Q);
  EXPECT_LT(lyap_residual(A, Q, P), 1e-13);
  // The rotation block's solution is I/(1 − 0.81).
  EXPECT_NEAR(P(0, 0), 1.0 / (1.0 - 0.81), 1e-12);
  EXPECT_NEAR(P(0, 1), 0.0, 1e-12);
}

TEST(Schur, SpectralRadiusAndMargin) {
  EXPECT_NEAR(spectral_radius(seed_A()), 1.0, 1e-7);  // Jordan block: eigenvalue 1 (defective)
  const Matrix R = (Matrix(2, 2) << 0, -0.5, 0.5, 0).finished();
  EXPECT_NEAR(spectral_radius(R), 0.5, 1e-15);
  EXPECT_TRUE(is_schur(R));
  EXPECT_TRUE(is_schur(R, 0.4));
  EXPECT_FALSE(is_schur(R, 0.5));
  EXPECT_FALSE(is_schur(seed_A()));
  EXPECT_THROW(spectral_radius(Matrix(2, 3)), DimensionError);
}

namespace {
template <class F>
std::string error_argument(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.argument();
  } catch (const std::exception& e) {
    return std::string("other: ") + e.what();
  }
  return "no exception";
}
template <class F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no exception";
}
}  // namespace

TEST(Lqr, BadInputNamesTheArgument) {
  const Matrix A = seed_A(), B = seed_B(), I2 = Matrix::Identity(2, 2);
  EXPECT_EQ(error_argument([&] { lqr(Matrix(2, 3), B, I2, I2); }), "A");
  EXPECT_EQ(error_argument([&] { lqr(A, Matrix(3, 2), I2, I2); }), "B");
  EXPECT_EQ(error_argument([&] { lqr(A, B, Matrix::Identity(3, 3), I2); }), "Q");
  EXPECT_EQ(error_argument([&] { lqr(A, B, I2, Matrix::Identity(1, 1)); }), "R");
  Matrix An = A;
  An(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(error_argument([&] { lqr(An, B, I2, I2); }), "A");
  Matrix Qi = I2;
  Qi(1, 1) = -0.5;  // indefinite
  EXPECT_EQ(error_argument([&] { lqr(A, B, Qi, I2); }), "Q");
  EXPECT_NE(error_message([&] { lqr(A, B, Qi, I2); }).find("semidefinite"), std::string::npos);
  Matrix Qa = I2;
  Qa(0, 1) = 0.3;  // not symmetric
  EXPECT_EQ(error_argument([&] { lqr(A, B, Qa, I2); }), "Q");
  const Matrix Rs = (Matrix(2, 2) << 1, 1, 1, 1).finished();  // singular
  EXPECT_EQ(error_argument([&] { lqr(A, B, I2, Rs); }), "R");
  EXPECT_NE(error_message([&] { lqr(A, B, I2, Rs); }).find("positive definite"), std::string::npos);
  // Not stabilisable: an unstable mode (λ = 2) that B cannot reach.
  const Matrix Au = (Matrix(2, 2) << 0.5, 0, 0, 2).finished();
  const Matrix Bu = (Matrix(2, 1) << 1, 0).finished();
  EXPECT_EQ(error_argument([&] { lqr(Au, Bu, I2, Matrix::Identity(1, 1)); }), "(A, B)");
  EXPECT_NE(error_message([&] { lqr(Au, Bu, I2, Matrix::Identity(1, 1)); }).find("stabilisable"),
            std::string::npos);
  EXPECT_EQ(error_argument([&] { solve_dare(Au, Bu, I2, Matrix::Identity(1, 1)); }), "(A, B)");
  // (Q, A) with an unobservable mode on the unit circle: no stabilising solution.
  const Matrix Am = (Matrix(2, 2) << 1, 0, 0, 0.5).finished();
  const Matrix Bm = I2;
  const Matrix Qm = (Matrix(2, 2) << 0, 0, 0, 1).finished();
  EXPECT_EQ(error_argument([&] { lqr(Am, Bm, Qm, I2); }), "Q");
}

TEST(Lyapunov, BadInput) {
  const Matrix I2 = Matrix::Identity(2, 2);
  EXPECT_EQ(error_argument([&] { solve_discrete_lyapunov(seed_A(), I2); }), "A");  // not Schur
  EXPECT_NE(error_message([&] { solve_discrete_lyapunov(seed_A(), I2); }).find("spectral radius"),
            std::string::npos);
  EXPECT_EQ(error_argument([&] { solve_discrete_lyapunov(0.5 * I2, Matrix::Identity(3, 3)); }),
            "Q");
  EXPECT_EQ(error_argument([&] { solve_discrete_lyapunov(Matrix(2, 3), I2); }), "A");
  Matrix Qn = I2;
  Qn(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_argument([&] { solve_discrete_lyapunov(0.5 * I2, Qn); }), "Q");
}
