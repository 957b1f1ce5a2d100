// Polyhedron basics: construction and validation, affine maps, LP queries, redundancy removal,
// inclusion, Fourier–Motzkin projection; each with bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "trackmpc/core.hpp"
#include "trackmpc/sets.hpp"

using namespace trackmpc;
using namespace trackmpc::sets;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

Polyhedron unit_box(Index n) {
  return Polyhedron::box(-Vector::Ones(n), Vector::Ones(n));
}

// A random bounded polytope around the origin: m random unit normals with offsets in [0.5, 1.5]
// plus a box |x| <= 3 so that it is bounded.
Polyhedron random_polytope(std::mt19937_64& rng, Index n, Index m) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uni(0.5, 1.5);
  Matrix H(m + 2 * n, n);
  Vector h(m + 2 * n);
  for (Index i = 0; i < m; ++i) {
    for (Index j = 0; j < n; ++j) H(i, j) = normal(rng);
    H.row(i).normalize();
    h(i) = uni(rng);
  }
  H.bottomRows(2 * n) << Matrix::Identity(n, n), -Matrix::Identity(n, n);
  h.tail(2 * n).setConstant(3.0);
  return Polyhedron(H, h);
}
}  // namespace

TEST(Polyhedron, ConstructionAndValidation) {
  Matrix H(2, 2);
  H << 1, 0, 0, 1;
  Polyhedron P(H, Vector::Ones(2));
  EXPECT_EQ(P.dim(), 2);
  EXPECT_EQ(P.num_constraints(), 2);
  EXPECT_EQ(P.num_equalities(), 0);
  EXPECT_EQ(P.H_eq().cols(), 2);
  try {
    Polyhedron(H, Vector::Ones(3));
    FAIL();
  } catch (const DimensionError& e) {
    EXPECT_EQ(e.argument(), "h");
  }
  Matrix Hn = H;
  Hn(1, 0) = std::nan("");
  EXPECT_THROW(Polyhedron(Hn, Vector::Ones(2)), InvalidArgument);
  Vector hinf = Vector::Ones(2);
  hinf(0) = kInf;
  EXPECT_THROW(Polyhedron(H, hinf), InvalidArgument);
  EXPECT_THROW(Polyhedron(H, Vector::Ones(2), Matrix::Ones(1, 3), Vector::Ones(1)), DimensionError);
  EXPECT_THROW(Polyhedron(H, Vector::Ones(2), Matrix::Ones(1, 2), Vector::Ones(2)), DimensionError);
  // Only equalities.
  Polyhedron L(Matrix(), Vector(), Matrix::Ones(1, 3), Vector::Ones(1));
  EXPECT_EQ(L.dim(), 3);
  EXPECT_TRUE(L.contains(Vector::Constant(3, 1.0 / 3)));
  EXPECT_FALSE(L.contains(Vector::Zero(3)));
  EXPECT_EQ(Polyhedron::universe(4).dim(), 4);
  EXPECT_THROW(Polyhedron::universe(-1), InvalidArgument);
}

TEST(Polyhedron, BoxAndProduct) {
  Vector lo(3), hi(3);
  lo << -1, -kInf, 0;
  hi << 2, 5, kInf;
  Polyhedron B = Polyhedron::box(lo, hi);
  EXPECT_EQ(B.num_constraints(), 4);
  EXPECT_TRUE(B.contains(Vector3(2, -1e6, 1e6)));
  EXPECT_FALSE(B.contains(Vector3(2.1, 0, 0)));
  EXPECT_FALSE(B.is_bounded());
  EXPECT_TRUE(unit_box(3).is_bounded());
  EXPECT_THROW(Polyhedron::box(hi, lo), InvalidArgument);
  EXPECT_THROW(Polyhedron::box(Vector::Zero(2), Vector::Ones(3)), DimensionError);
  Polyhedron C = Polyhedron::cartesian_product(unit_box(2), B);
  EXPECT_EQ(C.dim(), 5);
  EXPECT_EQ(C.num_constraints(), 8);
  Vector z(5);
  z << 1, -1, 2, 0, 3;
  EXPECT_TRUE(C.contains(z));
  z(0) = 1.5;
  EXPECT_FALSE(C.contains(z));
}

TEST(Polyhedron, AffineMaps) {
  const Polyhedron B = unit_box(2);
  Matrix M(2, 2);
  M << 2, 1, 0, 1;
  const Vector t = Eigen::Vector2d(1, -1);
  // Image: vertices map to M v + t; support in d equals max over the mapped vertices.
  const Polyhedron I = B.affine_image(M, t);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector2d d(normal(rng), normal(rng));
    double best = -kInf;
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) best = std::max(best, d.dot(M * Eigen::Vector2d(sx, sy) + t));
    }
    EXPECT_NEAR(I.support(d), best, 1e-8);
  }
  // Preimage of the image is the box again; preimage under a non-square map works too.
  EXPECT_TRUE(I.affine_preimage(M, t).equals(B));
  Matrix P1(2, 1);
  P1 << 1, 1;
  const Polyhedron line = B.affine_preimage(P1, Eigen::Vector2d(0.5, 0));  // s: |s+0.5|,|s| <= 1
  EXPECT_EQ(line.dim(), 1);
  EXPECT_NEAR(line.support(Vector::Ones(1)), 0.5, 1e-9);
  EXPECT_NEAR(line.support(-Vector::Ones(1)), 1.0, 1e-9);
  // Translate and scale.
  EXPECT_TRUE(B.translate(t).contains(Eigen::Vector2d(2, 0)));
  EXPECT_NEAR(B.scale(0.5, Eigen::Vector2d(1, 1)).support(Eigen::Vector2d(-1, 0)), 0.0, 1e-9);
  EXPECT_NEAR(B.scale(0.99).support(Eigen::Vector2d(1, 0)), 0.99, 1e-9);
  // Bad input.
  Matrix S(2, 2);
  S << 1, 2, 2, 4;
  try {
    B.affine_image(S, t);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "M");
    EXPECT_NE(std::string(e.what()).find("invertible"), std::string::npos);
  }
  EXPECT_THROW(B.affine_image(Matrix::Identity(3, 3), Vector::Zero(3)), DimensionError);
  EXPECT_THROW(B.affine_preimage(Matrix::Identity(3, 3), Vector::Zero(3)), DimensionError);
  EXPECT_THROW(B.affine_preimage(M, Vector::Zero(3)), DimensionError);
  EXPECT_THROW(B.translate(Vector::Zero(3)), DimensionError);
  EXPECT_THROW(B.scale(0.0), InvalidArgument);
  EXPECT_THROW(B.scale(-1.0), InvalidArgument);
  EXPECT_THROW(B.scale(1.0, Vector::Zero(1)), DimensionError);
  EXPECT_THROW(B.intersect(unit_box(3)), DimensionError);
  EXPECT_THROW(B.contains(Vector::Zero(3)), DimensionError);
}

TEST(Polyhedron, EmptinessSupportChebyshev) {
  const Polyhedron B = unit_box(2);
  EXPECT_FALSE(B.is_empty());
  const Polyhedron far = B.translate(Eigen::Vector2d(5, 0));
  const Polyhedron none = B.intersect(far);
  EXPECT_TRUE(none.is_empty());
  EXPECT_TRUE(none.is_bounded());
  EXPECT_EQ(none.support(Eigen::Vector2d(1, 0)), -kInf);
  EXPECT_THROW(none.chebyshev_center(), InfeasibleError);
  // A touching intersection (a segment) is not empty.
  EXPECT_FALSE(B.intersect(B.translate(Eigen::Vector2d(2, 0))).is_empty());
  EXPECT_NEAR(B.support(Eigen::Vector2d(1, 2)), 3.0, 1e-9);
  const Polyhedron half = Polyhedron::box(Eigen::Vector2d(0, -kInf), Eigen::Vector2d(kInf, kInf));
  EXPECT_EQ(half.support(Eigen::Vector2d(1, 0)), kInf);
  EXPECT_NEAR(half.support(Eigen::Vector2d(-1, 0)), 0.0, 1e-12);
  const ChebyshevBall ball = B.scale(2.0).translate(Eigen::Vector2d(1, 1)).chebyshev_center();
  EXPECT_NEAR(ball.radius, 2.0, 1e-9);
  EXPECT_NEAR((ball.center - Eigen::Vector2d(1, 1)).norm(), 0.0, 1e-8);
  EXPECT_EQ(half.chebyshev_center().radius, kInf);
  // With an equality the ball lives in the hyperplane x2 = 0.5 of the 3-D box.
  Polyhedron slab(unit_box(3).H(), unit_box(3).h(), Eigen::RowVector3d(0, 0, 1),
                  Vector::Constant(1, 0.5));
  EXPECT_NEAR(slab.chebyshev_center().radius, 1.0, 1e-9);
  Matrix dirs = Matrix::Identity(2, 2);
  const Vector s = B.support_all(dirs);
  EXPECT_NEAR(s(0), 1.0, 1e-9);
  EXPECT_THROW(B.support(Vector::Zero(3)), DimensionError);
  EXPECT_THROW(B.support_all(Matrix::Identity(3, 3)), DimensionError);
}

TEST(Polyhedron, RemoveRedundantKeepsSetRandom) {
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    const Index n = 2 + trial % 4;
    const Polyhedron P = random_polytope(rng, n, 4 + 2 * n);
    const Polyhedron R = P.remove_redundant();
    ASSERT_TRUE(R.equals(P)) << "trial " << trial;
    // Add redundant rows: scaled copies, loosened copies, zero rows, convex combinations of
    // existing rows with loosened offsets; all must be removed again.
    Matrix H = P.H();
    Vector h = P.h();
    const Index m = H.rows();
    Matrix Hx(m + 8, n);
    Vector hx(m + 8);
    Hx.topRows(m) = H;
    hx.head(m) = h;
    for (int k = 0; k < 8; ++k) {
      const Index i = static_cast<Index>(uni(rng) * m) % m,
                  j = static_cast<Index>(uni(rng) * m) % m;
      const double a = uni(rng);
      switch (k % 4) {
        case 0:
          Hx.row(m + k) = 3.0 * H.row(i);
          hx(m + k) = 3.0 * h(i);
          break;  // duplicate
        case 1:
          Hx.row(m + k) = H.row(i);
          hx(m + k) = h(i) + 0.1 + uni(rng);
          break;
        case 2:
          Hx.row(m + k).setZero();
          hx(m + k) = uni(rng);
          break;
        default:
          Hx.row(m + k) = a * H.row(i) + (1 - a) * H.row(j);
          hx(m + k) = a * h(i) + (1 - a) * h(j) + 0.05;
      }
    }
    const Polyhedron Px(Hx, hx);
    const Polyhedron Rx = Px.remove_redundant();
    EXPECT_TRUE(Rx.equals(P)) << "trial " << trial;
    EXPECT_EQ(Rx.num_constraints(), R.num_constraints()) << "trial " << trial;
    // Rows come out unit-norm.
    for (Index i = 0; i < Rx.num_constraints(); ++i) EXPECT_NEAR(Rx.H().row(i).norm(), 1.0, 1e-12);
    // Every kept row is irredundant: dropping it enlarges the set.
    for (Index i = 0; i < R.num_constraints(); ++i) {
      Matrix Hd(R.num_constraints() - 1, n);
      Vector hd(Hd.rows());
      for (Index k = 0, q = 0; k < R.num_constraints(); ++k) {
        if (k == i) continue;
        Hd.row(q) = R.H().row(k);
        hd(q++) = R.h()(k);
      }
      EXPECT_GT(Polyhedron(Hd, hd).support(R.H().row(i).transpose()), R.h()(i) + 1e-6);
    }
  }
}

TEST(Polyhedron, RemoveRedundantSpecialCases) {
  // Box plus x0 + x1 <= 2 (touches at a vertex: weakly redundant) and x0 <= 5.
  Matrix H(6, 2);
  H << 1, 0, -1, 0, 0, 1, 0, -1, 1, 1, 1, 0;
  Vector h(6);
  h << 1, 1, 1, 1, 2, 5;
  const Polyhedron R = Polyhedron(H, h).remove_redundant();
  EXPECT_EQ(R.num_constraints(), 4);
  // Equalities are kept, duplicated (and negated) ones dropped; inequalities implied by them go.
  Matrix E(2, 2);
  E << 1, 0, -2, 0;
  Vector e(2);
  e << 0.5, -1.0;
  const Polyhedron Q = Polyhedron(unit_box(2).H(), unit_box(2).h(), E, e).remove_redundant();
  EXPECT_EQ(Q.num_equalities(), 1);
  EXPECT_EQ(Q.num_constraints(), 2);  // only |x1| <= 1 remains
  // Empty polyhedra become the canonical empty set.
  const Polyhedron none = unit_box(2).intersect(unit_box(2).translate(Eigen::Vector2d(3, 0)));
  const Polyhedron Rn = none.remove_redundant();
  EXPECT_TRUE(Rn.is_empty());
  EXPECT_EQ(Rn.num_constraints(), 2);
  EXPECT_THROW(unit_box(2).remove_redundant(-1.0), InvalidArgument);
  // Unbounded polyhedra: a half-plane with a redundant parallel row.
  Matrix Hh(2, 2);
  Hh << 1, 0, 2, 0;
  Vector hh(2);
  hh << 1, 4;
  EXPECT_EQ(Polyhedron(Hh, hh).remove_redundant().num_constraints(), 1);
}

TEST(Polyhedron, Inclusion) {
  const Polyhedron B = unit_box(2);
  EXPECT_TRUE(B.scale(0.5).is_subset_of(B));
  EXPECT_FALSE(B.is_subset_of(B.scale(0.5)));
  EXPECT_TRUE(B.equals(B.remove_redundant()));
  EXPECT_FALSE(B.equals(B.translate(Eigen::Vector2d(1e-4, 0))));
  const Polyhedron none = B.intersect(B.translate(Eigen::Vector2d(3, 0)));
  EXPECT_TRUE(none.is_subset_of(B));
  EXPECT_FALSE(B.is_subset_of(none));
  const Polyhedron half = Polyhedron::box(Eigen::Vector2d(0, -kInf), Eigen::Vector2d(kInf, kInf));
  EXPECT_FALSE(half.is_subset_of(B));
  EXPECT_TRUE(B.translate(Eigen::Vector2d(1, 0)).is_subset_of(half));
  // Equalities of the superset are checked in both directions.
  const Polyhedron line(Matrix(0, 2), Vector(), Eigen::RowVector2d(0, 1), Vector::Zero(1));
  const Polyhedron seg = B.intersect(line);
  EXPECT_TRUE(seg.is_subset_of(line));
  EXPECT_FALSE(B.is_subset_of(line));
  EXPECT_THROW(B.is_subset_of(unit_box(3)), DimensionError);
  EXPECT_THROW(B.is_subset_of(B, -1.0), InvalidArgument);
}

// Fourier–Motzkin projection against the exact 2-D projection and against support functions
// (the support of a projection in d equals the support of P in (d, 0)).
TEST(Polyhedron, FourierMotzkinProjection) {
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 15; ++trial) {
    const Index n = 3 + trial % 3;
    const Polyhedron P = random_polytope(rng, n, 6);
    const Polyhedron F = P.project({2, 0});
    ASSERT_EQ(F.dim(), 2);
    const Polyhedron G = P.project_2d(2, 0).to_polyhedron();
    EXPECT_TRUE(F.equals(G, 1e-6)) << "trial " << trial;
    const Polyhedron F3 = P.project({0, 1, 2});
    for (int k = 0; k < 10; ++k) {
      Vector d = Vector::Zero(n);
      for (Index j = 0; j < 3; ++j) d(j) = normal(rng);
      EXPECT_NEAR(F3.support(d.head(3)), P.support(d), 1e-7) << "trial " << trial;
    }
  }
  // With equalities: the plane x0 + x1 + x2 = 0 inside the unit cube, projected on (x0, x1), is
  // the hexagon |x0| <= 1, |x1| <= 1, |x0 + x1| <= 1.
  Polyhedron plane(unit_box(3).H(), unit_box(3).h(), Eigen::RowVector3d(1, 1, 1), Vector::Zero(1));
  const Polyhedron hex = plane.project({0, 1});
  EXPECT_EQ(hex.num_constraints(), 6);
  EXPECT_NEAR(plane.project_2d(0, 1).area(), 3.0, 1e-9);
  EXPECT_TRUE(hex.equals(plane.project_2d(0, 1).to_polyhedron(), 1e-8));
  EXPECT_THROW(plane.project({}), InvalidArgument);
  EXPECT_THROW(plane.project({0, 0}), InvalidArgument);
  EXPECT_THROW(plane.project({3}), InvalidArgument);
}
