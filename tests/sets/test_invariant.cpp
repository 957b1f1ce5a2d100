// Maximal admissible invariant sets: the seed's terminal sets (theory.md B.4, G3), random Schur
// systems checked for invariance (is_invariant) and maximality (simulation), the invariant set
// for tracking (theory.md A.2), non-finitely-determined cases and bad input.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <random>

#include "trackmpc/core.hpp"
#include "trackmpc/model.hpp"
#include "trackmpc/sets.hpp"

using namespace trackmpc;
using namespace trackmpc::sets;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

struct DoubleIntegrator {
  Matrix A{2, 2}, B{2, 2}, K{2, 2};
  Polyhedron Z;  // {|x|∞ <= 5, |u|∞ <= 0.3} in (x, u)
  DoubleIntegrator() {
    A << 1, 1, 0, 1;
    B << 0, 0.5, 1, 0.5;
    // The LQR gain for Q = R = I (theory.md B.2), u = K x.
    K = model::lqr(A, B, Matrix::Identity(2, 2), Matrix::Identity(2, 2)).K;
    Vector lo(4), hi(4);
    lo << -5, -5, -0.3, -0.3;
    hi << 5, 5, 0.3, 0.3;
    Z = Polyhedron::box(lo, hi);
  }
  Matrix A_cl() const { return A + B * K; }
  // Constraint set of the error e = x − x_r under u = K e + u_r: (e + x_r, K e + u_r) ∈ Z.
  Polyhedron error_constraints(const Vector& x_r, const Vector& u_r) const {
    Matrix M(4, 2);
    M << Matrix::Identity(2, 2), K;
    Vector t(4);
    t << x_r, u_r;
    return Z.affine_preimage(M, t);
  }
};

double spectral_radius(const Matrix& A) {
  return A.eigenvalues().cwiseAbs().maxCoeff();
}
}  // namespace

TEST(InvariantSet, SeedTerminalSets) {
  const DoubleIntegrator di;
  ASSERT_LT(spectral_radius(di.A_cl()), 0.4);
  EXPECT_NEAR(di.K(1, 1), -0.8844200697, 1e-8);  // the gain of theory.md B.2
  struct Case {
    double r;
    Index facets;
  };
  for (const Case& c : {Case{-2.0, 4}, Case{4.5, 5}}) {
    const Vector x_r = Eigen::Vector2d(c.r, 0), u_r = Vector::Zero(2);
    const InvariantSetResult O = maximal_invariant_set(di.A_cl(), di.error_constraints(x_r, u_r));
    EXPECT_EQ(O.iterations, 0) << "r = " << c.r;  // |K e| <= 0.3 is invariant already
    const Polyhedron Xf = O.set.translate(x_r);
    EXPECT_EQ(Xf.num_constraints(), c.facets) << "r = " << c.r;
    EXPECT_TRUE(is_invariant(di.A_cl(), O.set));
    EXPECT_TRUE(Xf.contains(x_r));
    // For r = 4.5 the facet x1 <= 5 is active: the set touches it.
    const double top = Xf.support(Eigen::Vector2d(1, 0));
    if (c.r == 4.5) {
      EXPECT_NEAR(top, 5.0, 1e-9);
    } else {
      EXPECT_LT(top, 5.0 - 1e-3);
    }
    // Every point of X_f gives admissible (x, u) = (x, K(x − x_r) + u_r) along its trajectory.
    const Matrix V = Xf.vertices_2d();
    for (Index k = 0; k < V.cols(); ++k) {
      Vector e = V.col(k) - x_r;
      for (int step = 0; step < 30; ++step) {
        Vector z(4);
        z << e + x_r, di.K * e + u_r;
        EXPECT_TRUE(di.Z.contains(z, 1e-8));
        e = di.A_cl() * e;
      }
    }
  }
}

// The invariant set for tracking (theory.md A.2, B.4): extended state w = (x, θ), A_w =
// [[A+BK, BL],[0, I]], W_λ = {(x, Kx + Lθ) ∈ Z, M_θ θ ∈ λZ}. λ = 0.99 makes it finitely
// determined after a few steps with about two dozen irredundant facets.
TEST(InvariantSet, InvariantSetForTracking) {
  const DoubleIntegrator di;
  Matrix Mtheta(4, 2);
  Mtheta << 1, 0, 0, -0.5, 0, -0.5, 0, 1;  // theory.md B.1: x_s = (θ1, −θ2/2), u_s = (−θ2/2, θ2)
  Matrix KI(2, 4);
  KI << -di.K, Matrix::Identity(2, 2);
  const Matrix L = KI * Mtheta;
  Matrix Aw = Matrix::Zero(4, 4);
  Aw.topLeftCorner(2, 2) = di.A_cl();
  Aw.topRightCorner(2, 2) = di.B * L;
  Aw.bottomRightCorner(2, 2).setIdentity();
  // (x, Kx + Lθ) = [[I, 0], [K, L]] w ∈ Z and M_θ θ = [0, M_θ] w ∈ λZ.
  Matrix M1 = Matrix::Zero(4, 4);
  M1.topLeftCorner(2, 2).setIdentity();
  M1.bottomLeftCorner(2, 2) = di.K;
  M1.bottomRightCorner(2, 2) = L;
  Matrix M2 = Matrix::Zero(4, 4);
  M2.rightCols(2) = Mtheta;
  const Polyhedron W = di.Z.affine_preimage(M1, Vector::Zero(4))
                           .intersect(di.Z.scale(0.99).affine_preimage(M2, Vector::Zero(4)));
  const InvariantSetResult G = maximal_invariant_set(Aw, W);
  EXPECT_GE(G.iterations, 1);
  EXPECT_LE(G.iterations, 20);
  EXPECT_GE(G.set.num_constraints(), 15);
  EXPECT_LE(G.set.num_constraints(), 40);
  EXPECT_TRUE(is_invariant(Aw, G.set));
  EXPECT_TRUE(G.set.is_subset_of(W));
  // λ = 1 gives a set that contains the λ = 0.99 one whenever it is finitely determined
  // (theory.md A.2: O^w_{∞,λ} grows towards the λ = 1 set as λ → 1).
  const Polyhedron W1 = di.Z.affine_preimage(M1, Vector::Zero(4))
                            .intersect(di.Z.affine_preimage(M2, Vector::Zero(4)));
  const InvariantSetResult G1 = maximal_invariant_set(Aw, W1);
  EXPECT_TRUE(G.set.is_subset_of(G1.set));
  EXPECT_TRUE(is_invariant(Aw, G1.set));
}

// Random Schur systems: the result is invariant, inside X, and maximal — a random point of X
// belongs to O_∞ exactly when its simulated trajectory stays in X.
TEST(InvariantSet, RandomSchurSystemsInvariantAndMaximal) {
  std::mt19937_64 rng(777);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uni(-1.0, 1.0), off(0.5, 1.5);
  int nontrivial = 0;
  for (int trial = 0; trial < 25; ++trial) {
    const Index n = 2 + trial % 3;
    Matrix A(n, n);
    for (Index i = 0; i < n; ++i) {
      for (Index j = 0; j < n; ++j) A(i, j) = normal(rng);
    }
    A *= (0.6 + 0.35 * (uni(rng) + 1) / 2) / spectral_radius(A);
    const Index m = 2 * n + 2;
    Matrix H(m, n);
    Vector h(m);
    for (Index i = 0; i < m; ++i) {
      for (Index j = 0; j < n; ++j) H(i, j) = normal(rng);
      h(i) = off(rng) * H.row(i).norm();
    }
    const Polyhedron X(H, h);
    if (!X.is_bounded()) continue;
    const InvariantSetResult O = maximal_invariant_set(A, X);
    if (O.iterations > 0) ++nontrivial;
    EXPECT_TRUE(is_invariant(A, O.set)) << "trial " << trial;
    EXPECT_TRUE(O.set.is_subset_of(X)) << "trial " << trial;
    const double radius = 2.0 * X.chebyshev_center().radius + 3.0;
    for (int k = 0; k < 200; ++k) {
      Vector x(n);
      for (Index j = 0; j < n; ++j) x(j) = radius * uni(rng);
      if (!X.contains(x)) continue;
      bool stays = true;
      Vector y = x;
      for (int step = 0; step < 400 && stays; ++step) {
        stays = X.contains(y, 1e-12);
        y = A * y;
      }
      // Skip points within 1e-6 of O_∞'s boundary, where the two tests may disagree by rounding.
      const double margin = (O.set.H() * x - O.set.h()).maxCoeff();
      if (std::abs(margin) < 1e-6) continue;
      EXPECT_EQ(O.set.contains(x), stays) << "trial " << trial << " margin " << margin;
    }
  }
  EXPECT_GE(nontrivial, 5);
}

TEST(InvariantSet, SpecialCases) {
  // X itself invariant (A = 0.5 I): t* = 0 and the set equals X.
  const Polyhedron B = Polyhedron::box(-Vector::Ones(2), Vector::Ones(2));
  const InvariantSetResult r0 = maximal_invariant_set(0.5 * Matrix::Identity(2, 2), B);
  EXPECT_EQ(r0.iterations, 0);
  EXPECT_TRUE(r0.set.equals(B));
  // Unbounded X with an observable pair: X = {|x1| <= 1}, A = 0.5 [[1, 1], [0, 1]]: O_∞ is
  // bounded (x2 is seen through x1 after one step).
  Matrix A(2, 2);
  A << 0.5, 0.5, 0, 0.5;
  const Polyhedron strip = Polyhedron::box(Eigen::Vector2d(-1, -kInf), Eigen::Vector2d(1, kInf));
  const InvariantSetResult rs = maximal_invariant_set(A, strip);
  EXPECT_GE(rs.iterations, 1);
  EXPECT_TRUE(rs.set.is_bounded());
  EXPECT_TRUE(is_invariant(A, rs.set));
  // Unbounded X whose unobservable direction is harmless: a diagonal Schur A keeps the strip
  // invariant at once, and O_∞ stays unbounded.
  const InvariantSetResult ru = maximal_invariant_set(0.5 * Matrix::Identity(2, 2), strip);
  EXPECT_EQ(ru.iterations, 0);
  EXPECT_FALSE(ru.set.is_bounded());
  // A rotation by an irrational angle keeps a box's O_∞ a disc: not finitely determined.
  const double a = 1.0;
  Matrix R(2, 2);
  R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  try {
    maximal_invariant_set(R, B, 50);
    FAIL();
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("not finitely determined after 50 iterations; tighten "
                                         "with lambda < 1 or check that A_cl is Schur"),
              std::string::npos);
  }
  // Equalities in X: the x2 = 0 line is invariant under a diagonal A.
  Polyhedron line(B.H(), B.h(), Eigen::RowVector2d(0, 1), Vector::Zero(1));
  Matrix D(2, 2);
  D << 0.9, 0, 0, 0.5;
  const InvariantSetResult rl = maximal_invariant_set(D, line);
  EXPECT_TRUE(is_invariant(D, rl.set));
  EXPECT_TRUE(rl.set.equals(line));
  // A set that is not invariant is detected.
  EXPECT_FALSE(is_invariant(R, B));
  EXPECT_TRUE(is_invariant(R, B.intersect(B.translate(Eigen::Vector2d(5, 0)))));  // empty
}

TEST(InvariantSet, BadInput) {
  const Polyhedron B = Polyhedron::box(-Vector::Ones(2), Vector::Ones(2));
  const Matrix A = 0.5 * Matrix::Identity(2, 2);
  try {
    maximal_invariant_set(Matrix::Identity(3, 3), B);
    FAIL();
  } catch (const DimensionError& e) {
    EXPECT_EQ(e.argument(), "A_cl");
  }
  EXPECT_THROW(maximal_invariant_set(Matrix::Identity(2, 3), B), DimensionError);
  Matrix An = A;
  An(0, 1) = std::nan("");
  EXPECT_THROW(maximal_invariant_set(An, B), InvalidArgument);
  EXPECT_THROW(maximal_invariant_set(A, B, -1), InvalidArgument);
  EXPECT_THROW(maximal_invariant_set(A, B, 10, 0.0), InvalidArgument);
  const Polyhedron none = B.intersect(B.translate(Eigen::Vector2d(5, 0)));
  EXPECT_THROW(maximal_invariant_set(A, none), InfeasibleError);
  // The origin outside X with a Schur A: O_∞ is empty.
  try {
    maximal_invariant_set(A, B.translate(Eigen::Vector2d(3, 0)));
    FAIL();
  } catch (const InfeasibleError& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos);
  }
  EXPECT_THROW(is_invariant(Matrix::Identity(3, 3), B), DimensionError);
  EXPECT_THROW(is_invariant(A, B, -1.0), InvalidArgument);
}
