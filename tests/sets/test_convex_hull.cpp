// Polygon::convex_hull on degenerate input: collinear points on edges, duplicates, near-collinear
// points within the tolerance, and the rounding pattern that made it drop a true corner of the
// seed's Proj_x Z_s (area 2.205 instead of 2.940). Areas are checked against the area of the
// generating vertices (known in counter-clockwise order without any hull) or the side lengths.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "trackmpc/core.hpp"
#include "trackmpc/sets.hpp"

using namespace trackmpc;
using namespace trackmpc::sets;

namespace {
using Vec2 = Eigen::Vector2d;

Matrix to_matrix(const std::vector<Vec2>& pts) {
  Matrix M(2, static_cast<Index>(pts.size()));
  for (size_t k = 0; k < pts.size(); ++k) M.col(static_cast<Index>(k)) = pts[k];
  return M;
}

// Every consecutive triple turns strictly left and the first vertex is the lowest (then leftmost).
void expect_ccw_lowest_first(const Polygon& P) {
  const Matrix& V = P.vertices();
  const Index K = V.cols();
  for (Index k = 0; k < K && K >= 3; ++k) {
    const Vec2 o = V.col(k), a = V.col((k + 1) % K), b = V.col((k + 2) % K);
    const Vec2 u = a - o, w = b - a;
    EXPECT_GT(u.x() * w.y() - u.y() * w.x(), 0) << "vertex " << (k + 1) % K;
  }
  for (Index k = 1; k < K; ++k) {
    EXPECT_TRUE(V(1, 0) < V(1, k) || (V(1, 0) == V(1, k) && V(0, 0) < V(0, k))) << "vertex " << k;
  }
}

// The smallest distance from v to a vertex of P.
double distance_to_vertices(const Polygon& P, const Vec2& v) {
  double d = std::numeric_limits<double>::infinity();
  for (const Vec2& w : P.vertex_list()) d = std::min(d, (w - v).norm());
  return d;
}
}  // namespace

// The support points the 8-direction ring of Polyhedron::project_2d produced for the seed's
// Proj_x Z_s = [−4.95, 4.95] × [−0.1485, 0.1485]: the point on the right edge has an x larger by
// one ulp-sized step than the corners. The old tolerant chain test removed the corner
// (4.95, 0.1485) because it lies on the line through the edge point and (4.95, −0.1485).
TEST(ConvexHull, ThinRectangleWithEdgePointShiftedByRounding) {
  const double a = 4.95, b = 0.1485;
  std::vector<Vec2> ring = {
      {std::nextafter(a, 10.0), 0}, {a, b}, {a, b}, {-a, b}, {-a, b}, {-a, -b}, {-a, -b}, {a, -b}};
  for (double tol : {1e-12, 1e-9, 4.95e-8}) {
    const Polygon hull = Polygon::convex_hull(to_matrix(ring), tol);
    ASSERT_EQ(hull.num_vertices(), 4) << "tol " << tol;
    EXPECT_NEAR(hull.area(), (2 * a) * (2 * b), 1e-12) << "tol " << tol;
    for (const Vec2& corner : {Vec2(a, b), Vec2(-a, b), Vec2(-a, -b), Vec2(a, -b)}) {
      EXPECT_LT(distance_to_vertices(hull, corner), 1e-14) << "tol " << tol;
    }
    expect_ccw_lowest_first(hull);
  }
}

// Points on the edges (midpoints and random ones), exact and near duplicates of the vertices,
// interior points and points pushed outward from an edge by less than tol, shuffled, with every
// coordinate perturbed by a few ulps: the hull has exactly the generating vertices and their area.
TEST(ConvexHull, DegeneratePointCloudsRandom) {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  int cases = 0;
  for (int trial = 0; trial < 300; ++trial) {
    // A convex polygon with K vertices on an ellipse (strictly convex), random size and place.
    const int K = 3 + trial % 10;
    const double scale = std::pow(10.0, -3.0 + 6.0 * uni(rng));
    const double rx = scale * (0.1 + uni(rng)), ry = scale * (0.1 + uni(rng));
    const Vec2 centre(scale * (uni(rng) - 0.5) * 10, scale * (uni(rng) - 0.5) * 10);
    std::vector<double> gaps(K);
    for (double& g : gaps) g = 0.5 + uni(rng);
    double total = 0;
    for (double g : gaps) total += g;
    std::vector<Vec2> vertices;
    double angle = 2 * M_PI * uni(rng);
    for (int k = 0; k < K; ++k) {
      vertices.emplace_back(centre + Vec2(rx * std::cos(angle), ry * std::sin(angle)));
      angle += 2 * M_PI * gaps[k] / total;
    }
    const double tol = 1e-9 * scale;
    std::vector<Vec2> pts = vertices;
    for (int k = 0; k < K; ++k) {
      const Vec2 p = vertices[k], q = vertices[(k + 1) % K];
      const Vec2 e = q - p, outward = Vec2(e.y(), -e.x()).normalized();
      pts.push_back(0.5 * (p + q));
      for (int r = 0; r < 3; ++r) pts.push_back(p + uni(rng) * e);
      pts.push_back(p + uni(rng) * e + 0.5 * tol * uni(rng) * outward);     // within tol
      pts.push_back(p);                                                     // exact duplicate
      pts.push_back(p + 0.1 * tol * Vec2(uni(rng) - 0.5, uni(rng) - 0.5));  // near duplicate
      pts.push_back(centre + uni(rng) * (p - centre));                      // interior
    }
    for (Vec2& p : pts) {
      for (int c = 0; c < 2; ++c) p(c) *= 1 + 4e-16 * (uni(rng) - 0.5);
    }
    std::shuffle(pts.begin(), pts.end(), rng);
    const Polygon hull = Polygon::convex_hull(to_matrix(pts), tol);
    ASSERT_EQ(hull.num_vertices(), K) << "trial " << trial;
    EXPECT_NEAR(hull.area(), Polygon(to_matrix(vertices)).area(), 1e-8 * scale * scale)
        << "trial " << trial;
    for (const Vec2& v : vertices) EXPECT_LT(distance_to_vertices(hull, v), 2 * tol);
    expect_ccw_lowest_first(hull);
    ++cases;
  }
  EXPECT_EQ(cases, 300);
}

// A point outside an edge of the unit square is dropped when it is within tol of the edge and
// kept (a true vertex) when it is farther; collinear runs and duplicates collapse.
TEST(ConvexHull, NearCollinearToleranceAndDegenerateShapes) {
  const double tol = 1e-6;
  for (double out : {0.5 * tol, 0.99 * tol, 1.5 * tol, 10 * tol}) {
    Matrix pts(2, 5);
    pts << 0, 1, 1, 0, 0.3, 0, 0, 1, 1, -out;
    const Polygon hull = Polygon::convex_hull(pts, tol);
    const bool kept = out > tol;
    EXPECT_EQ(hull.num_vertices(), kept ? 5 : 4) << "out " << out;
    EXPECT_NEAR(hull.area(), kept ? 1.0 + 0.5 * out : 1.0, 1e-15) << "out " << out;
    expect_ccw_lowest_first(hull);
    if (kept) {
      EXPECT_EQ(hull.vertices()(0, 0), 0.3);
      EXPECT_EQ(hull.vertices()(1, 0), -out);
    }
  }
  // A run of collinear points (shuffled, with duplicates): the segment between its ends.
  Matrix line(2, 7);
  line << 2, -1, 0.5, 3, 3, -1, 1, 4, -2, 1, 6, 6, -2, 2;
  const Polygon seg = Polygon::convex_hull(line);
  ASSERT_EQ(seg.num_vertices(), 2);
  EXPECT_EQ(Vec2(seg.vertices().col(0)), Vec2(-1, -2));
  EXPECT_EQ(Vec2(seg.vertices().col(1)), Vec2(3, 6));
  EXPECT_EQ(seg.area(), 0.0);
  // A triangle thinner than tol becomes its longest side.
  Matrix thin(2, 3);
  thin << 0, 1, 0.5, 0, 0, 0.5e-9;
  EXPECT_EQ(Polygon::convex_hull(thin, 1e-9).num_vertices(), 2);
  EXPECT_EQ(Polygon::convex_hull(thin, 0.0).num_vertices(), 3);
  // Only duplicates: one point.
  const Polygon point = Polygon::convex_hull(Matrix::Constant(2, 4, 1.5));
  ASSERT_EQ(point.num_vertices(), 1);
  EXPECT_EQ(Vec2(point.vertices().col(0)), Vec2(1.5, 1.5));
  EXPECT_EQ(Polygon::convex_hull(Matrix(2, 0)).num_vertices(), 0);
}

// The hull as the result of an exact projection: a thin rectangle with equality rows (the shape
// of Proj_x Z_s), lifted to R^4 by a random orthogonal map; area against the side lengths.
TEST(ConvexHull, ThinRectangleProjectionsKeepAllCorners) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const double a = 1 + 5 * std::abs(normal(rng)), b = 1e-3 + 0.2 * std::abs(normal(rng));
    // x = T θ, θ ∈ [−1, 1]^2 and T = diag(a, b): Proj_x is [−a, a] × [−b, b].
    // θ = Q φ for a random rotation Q: the LPs run in the coordinates (x, φ).
    const double phi = 2 * M_PI * std::abs(normal(rng));
    Matrix Q(2, 2);
    Q << std::cos(phi), -std::sin(phi), std::sin(phi), std::cos(phi);
    Matrix T = Matrix::Zero(2, 2);
    T.diagonal() << a, b;
    Matrix H(4, 4);
    H << Matrix::Zero(2, 2), Q, Matrix::Zero(2, 2), -Q;
    const Vector h = Vector::Ones(4);
    Matrix Eq(2, 4);
    Eq << Matrix::Identity(2, 2), -T * Q;
    const Polyhedron P(H, h, Eq, Vector::Zero(2));
    const Polygon proj = P.project_2d(0, 1);
    ASSERT_EQ(proj.num_vertices(), 4) << "trial " << trial;
    EXPECT_NEAR(proj.area(), 4 * a * b, 1e-9 * a) << "trial " << trial;
    expect_ccw_lowest_first(proj);
  }
}

TEST(ConvexHull, BadInput) {
  EXPECT_THROW(Polygon::convex_hull(Matrix::Zero(2, 3), -1.0), InvalidArgument);
  EXPECT_THROW(Polygon::convex_hull(Matrix::Zero(2, 3), std::nan("")), InvalidArgument);
  EXPECT_THROW(Polygon::convex_hull(Matrix::Zero(2, 3), std::numeric_limits<double>::infinity()),
               InvalidArgument);
  Matrix bad = Matrix::Zero(2, 3);
  bad(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Polygon::convex_hull(bad), InvalidArgument);
  EXPECT_THROW(Polygon::convex_hull(Matrix::Zero(1, 3)), DimensionError);
}
