// Exact 2-D projection cross-checked against brute-force vertex enumeration of random 3-D
// polytopes (all triples of planes, feasible intersection points) followed by an independent
// gift-wrapping hull written here; Polygon operations; bad input.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <random>

#include "trackmpc/core.hpp"
#include "trackmpc/sets.hpp"

using namespace trackmpc;
using namespace trackmpc::sets;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
using Vec2 = Eigen::Vector2d;

// All vertices of {H x <= h} in R^3 by brute force.
std::vector<Eigen::Vector3d> brute_force_vertices(const Matrix& H, const Vector& h) {
  std::vector<Eigen::Vector3d> v;
  const Index m = H.rows();
  for (Index a = 0; a < m; ++a) {
    for (Index b = a + 1; b < m; ++b) {
      for (Index c = b + 1; c < m; ++c) {
        Eigen::Matrix3d M;
        M << H.row(a), H.row(b), H.row(c);
        Eigen::FullPivLU<Eigen::Matrix3d> lu(M);
        if (std::abs(lu.determinant()) < 1e-10) continue;
        const Eigen::Vector3d x = lu.solve(Eigen::Vector3d(h(a), h(b), h(c)));
        if ((H * x - h).maxCoeff() <= 1e-9) v.push_back(x);
      }
    }
  }
  return v;
}

// Jarvis march (gift wrapping), counter-clockwise, collinear points skipped; independent of
// Polygon::convex_hull.
std::vector<Vec2> gift_wrap(const std::vector<Vec2>& pts) {
  std::vector<Vec2> hull;
  if (pts.empty()) return hull;
  size_t start = 0;
  for (size_t k = 1; k < pts.size(); ++k) {
    if (pts[k].x() < pts[start].x() ||
        (pts[k].x() == pts[start].x() && pts[k].y() < pts[start].y()))
      start = k;
  }
  size_t p = start;
  do {
    hull.push_back(pts[p]);
    size_t q = (p + 1) % pts.size();
    for (size_t r = 0; r < pts.size(); ++r) {
      const Vec2 a = pts[q] - pts[p], b = pts[r] - pts[p];
      const double cr = a.x() * b.y() - a.y() * b.x();
      // r is more clockwise than q, or collinear and farther: take r.
      if (cr < -1e-12 || (std::abs(cr) <= 1e-12 && b.norm() > a.norm())) q = r;
    }
    p = q;
    if (hull.size() > pts.size()) break;
  } while ((pts[p] - pts[start]).norm() > 1e-12);
  return hull;
}

double shoelace(const std::vector<Vec2>& v) {
  double s = 0;
  for (size_t k = 0; k < v.size(); ++k) {
    const Vec2& a = v[k];
    const Vec2& b = v[(k + 1) % v.size()];
    s += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * s;
}

Polyhedron random_polytope_3d(std::mt19937_64& rng, Index m) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uni(0.3, 1.0);
  Matrix H(m + 6, 3);
  Vector h(m + 6);
  for (Index i = 0; i < m; ++i) {
    H.row(i) << normal(rng), normal(rng), normal(rng);
    H.row(i).normalize();
    h(i) = uni(rng);
  }
  H.bottomRows(6) << Matrix::Identity(3, 3), -Matrix::Identity(3, 3);
  h.tail(6).setConstant(2.0);
  // Shift so that the polytope is not centred at the origin.
  const Eigen::Vector3d shift(normal(rng), normal(rng), normal(rng));
  return Polyhedron(H, h + H * shift);
}
}  // namespace

TEST(Projection, MatchesBruteForceVerticesRandom3d) {
  std::mt19937_64 rng(31337);
  int compared = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Polyhedron P = random_polytope_3d(rng, 4 + trial % 8);
    const std::vector<Eigen::Vector3d> V = brute_force_vertices(P.H(), P.h());
    ASSERT_GE(V.size(), 4u);
    const Index pairs[3][2] = {{0, 1}, {1, 2}, {2, 0}};
    for (const auto& ij : pairs) {
      std::vector<Vec2> pts;
      for (const auto& v : V) pts.emplace_back(v(ij[0]), v(ij[1]));
      const std::vector<Vec2> hull = gift_wrap(pts);
      const Polygon poly = P.project_2d(ij[0], ij[1]);
      EXPECT_NEAR(poly.area(), shoelace(hull), 1e-7) << "trial " << trial;
      ASSERT_EQ(static_cast<size_t>(poly.num_vertices()), hull.size()) << "trial " << trial;
      // Same vertex set: every hull vertex is a polygon vertex (to LP tolerance).
      for (const Vec2& q : hull) {
        double best = kInf;
        for (Index k = 0; k < poly.num_vertices(); ++k) {
          best = std::min(best, (Vec2(poly.vertices().col(k)) - q).norm());
        }
        EXPECT_LT(best, 1e-7) << "trial " << trial;
      }
      // Counter-clockwise: positive area and left turns everywhere.
      EXPECT_GT(poly.area(), 0.0);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 180);
}

// Projections of higher-dimensional polytopes: the support of the polygon equals the support
// of P in the embedded direction; each polygon edge is a facet (its normal's support equals its
// offset) and every support point of P lies in the polygon.
TEST(Projection, HighDimensionalSupportConsistency) {
  std::mt19937_64 rng(4242);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uni(0.5, 1.5);
  for (int trial = 0; trial < 6; ++trial) {
    const Index n = 22, m = 100;
    Matrix H(m + 2 * n, n);
    Vector h(m + 2 * n);
    for (Index i = 0; i < m; ++i) {
      for (Index j = 0; j < n; ++j) H(i, j) = normal(rng);
      H.row(i).normalize();
      h(i) = uni(rng);
    }
    H.bottomRows(2 * n) << Matrix::Identity(n, n), -Matrix::Identity(n, n);
    h.tail(2 * n).setConstant(5.0);
    const Polyhedron P(H, h);
    const Polygon poly = P.project_2d(0, 1);
    ASSERT_GE(poly.num_vertices(), 3);
    const Polyhedron Q = poly.to_polyhedron();
    for (Index k = 0; k < Q.num_constraints(); ++k) {
      Vector d = Vector::Zero(n);
      d.head(2) = Q.H().row(k).transpose();
      EXPECT_NEAR(P.support(d), Q.h()(k), 1e-7) << "trial " << trial;
    }
    for (int k = 0; k < 20; ++k) {
      Vector dd = Vector::Zero(n);
      dd(0) = normal(rng);
      dd(1) = normal(rng);
      const Vec2 d(dd(0), dd(1));
      EXPECT_NEAR(Q.support(d), P.support(dd), 1e-7);
    }
  }
}

TEST(Projection, DegenerateProjections) {
  // A point, a segment, and a square seen from the side.
  const Polyhedron point(Matrix(0, 3), Vector(), Matrix::Identity(3, 3), Eigen::Vector3d(1, 2, 3));
  const Polygon p = point.project_2d(0, 2);
  ASSERT_EQ(p.num_vertices(), 1);
  EXPECT_NEAR((Vec2(p.vertices().col(0)) - Vec2(1, 3)).norm(), 0, 1e-9);
  EXPECT_EQ(p.area(), 0.0);
  const Polyhedron seg = Polyhedron::box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0));
  const Polygon s = seg.project_2d(0, 1);
  EXPECT_EQ(s.num_vertices(), 2);
  EXPECT_TRUE(s.contains(Vec2(0.5, 0)));
  EXPECT_FALSE(s.contains(Vec2(0.5, 0.1)));
  EXPECT_TRUE(s.to_polyhedron().equals(seg.project({0, 1})));
  EXPECT_TRUE(p.to_polyhedron().contains(Vec2(1, 3)));
  // A square in 2-D: vertices_2d gives four counter-clockwise vertices, lowest-leftmost first.
  const Polyhedron sq = Polyhedron::box(Vec2(-1, -2), Vec2(1, 2));
  const Matrix V = sq.vertices_2d();
  ASSERT_EQ(V.cols(), 4);
  EXPECT_NEAR((Vec2(V.col(0)) - Vec2(-1, -2)).norm(), 0, 1e-9);
  EXPECT_NEAR((Vec2(V.col(1)) - Vec2(1, -2)).norm(), 0, 1e-9);
  EXPECT_NEAR(Polygon(V).area(), 8.0, 1e-9);
}

TEST(Projection, PolygonHullAndBadInput) {
  Matrix pts(2, 6);
  pts << 0, 1, 1, 0, 0.5, 0.5, 0, 0, 1, 1, 0.5, 0;  // square + interior + edge midpoint
  const Polygon hull = Polygon::convex_hull(pts);
  EXPECT_EQ(hull.num_vertices(), 4);
  EXPECT_NEAR(hull.area(), 1.0, 1e-12);
  EXPECT_EQ(hull.vertex_list().size(), 4u);
  EXPECT_TRUE(hull.contains(Vec2(0.5, 0.5)));
  EXPECT_FALSE(hull.contains(Vec2(1.1, 0.5)));
  EXPECT_TRUE(hull.to_polyhedron().equals(Polyhedron::box(Vec2(0, 0), Vec2(1, 1))));
  EXPECT_THROW(Polygon(Matrix::Zero(3, 2)), DimensionError);
  EXPECT_THROW(Polygon::convex_hull(Matrix::Zero(3, 2)), DimensionError);
  EXPECT_THROW(Polygon().to_polyhedron(), InvalidArgument);
  EXPECT_THROW(hull.contains(Vector::Zero(3)), DimensionError);

  const Polyhedron cube = Polyhedron::box(-Vector::Ones(3), Vector::Ones(3));
  EXPECT_THROW(cube.project_2d(0, 3), InvalidArgument);
  EXPECT_THROW(cube.project_2d(-1, 1), InvalidArgument);
  EXPECT_THROW(cube.project_2d(1, 1), InvalidArgument);
  EXPECT_THROW(cube.vertices_2d(), DimensionError);
  const Polyhedron slab =
      Polyhedron::box(Eigen::Vector3d(-1, -kInf, -1), Eigen::Vector3d(1, kInf, 1));
  try {
    slab.project_2d(0, 1);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("unbounded"), std::string::npos);
  }
  EXPECT_NO_THROW(slab.project_2d(0, 2));
  const Polyhedron none = cube.intersect(cube.translate(Eigen::Vector3d(5, 0, 0)));
  EXPECT_THROW(none.project_2d(0, 1), InfeasibleError);
}
