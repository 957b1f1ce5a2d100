// Exact 2-D projection of a polyhedron (support-point refinement) and the Polygon type.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "sets_detail.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/progress.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::sets {

namespace {

using Vec2 = Eigen::Vector2d;

double cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Euclidean distance from p to the segment [a, b] (to the point a when a == b).
double segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 e = b - a;
  const double len2 = e.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(e) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + s * e)).norm();
}

}  // namespace

Polygon::Polygon(MatrixCRef vertices) {
  if (vertices.rows() != 2) {
    throw DimensionError(
        "vertices", "expected a 2xK matrix, got " + shape_string(vertices.rows(), vertices.cols()));
  }
  check_finite(vertices, "vertices");
  vertices_ = vertices;
}

Polygon Polygon::convex_hull(MatrixCRef points, double tol) {
  if (points.rows() != 2) {
    throw DimensionError(
        "points", "expected a 2xK matrix, got " + shape_string(points.rows(), points.cols()));
  }
  check_finite(points, "points");
  if (!(tol >= 0) || !std::isfinite(tol)) {
    throw InvalidArgument("tol", "expected a non-negative finite tolerance");
  }
  std::vector<Vec2> p;
  p.reserve(static_cast<size_t>(points.cols()));
  for (Index k = 0; k < points.cols(); ++k) p.emplace_back(points(0, k), points(1, k));
  std::sort(p.begin(), p.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  // Merge points closer than tol (after sorting, near points are close in the order, but not
  // necessarily adjacent: compare against every point kept so far within tol in x).
  std::vector<Vec2> q;
  for (const Vec2& v : p) {
    bool dup = false;
    for (auto it = q.rbegin(); it != q.rend() && v.x() - it->x() <= tol; ++it) {
      if ((v - *it).norm() <= tol) {
        dup = true;
        break;
      }
    }
    if (!dup) q.push_back(v);
  }
  // Andrew's monotone chain with the exact orientation test: a point is kept only where the
  // chain turns strictly left, so exactly collinear points are dropped. A tolerance here would be
  // wrong: the test "a is within tol of the line (o, b)" also holds when the chain doubles back
  // (o on the segment a–b), and it dropped the true corner of a thin rectangle whose edge
  // midpoint had an x larger by 1e-15 (Proj_x Z_s of the seed's example, area 2.205 not 2.940).
  std::vector<Vec2> hull;
  if (q.size() <= 2) {
    hull = q;
  } else {
    hull.resize(2 * q.size());
    size_t k = 0;
    for (size_t i = 0; i < q.size(); ++i) {
      while (k >= 2 && !(cross(hull[k - 2], hull[k - 1], q[i]) > 0)) --k;
      hull[k++] = q[i];
    }
    for (size_t i = q.size() - 1, t = k + 1; i-- > 0;) {
      while (k >= t && !(cross(hull[k - 2], hull[k - 1], q[i]) > 0)) --k;
      hull[k++] = q[i];
    }
    hull.resize(k - 1);
  }
  // Near-collinear points: a vertex within tol of the segment joining its two neighbours is
  // removed, the closest one first, until every vertex is farther than tol from that segment. A
  // strict vertex farther than tol from the rest of the hull is never removed.
  while (hull.size() > 2) {
    size_t worst = hull.size();
    double worst_dist = tol;
    for (size_t k = 0; k < hull.size(); ++k) {
      const Vec2& o = hull[(k + hull.size() - 1) % hull.size()];
      const Vec2& b = hull[(k + 1) % hull.size()];
      const double d = segment_distance(hull[k], o, b);
      if (d <= worst_dist) {
        worst = k;
        worst_dist = d;
      }
    }
    if (worst == hull.size()) break;
    hull.erase(hull.begin() + static_cast<std::ptrdiff_t>(worst));
  }
  // Start with the lowest vertex (the leftmost of the lowest ones), as vertices() documents.
  size_t first = 0;
  for (size_t k = 1; k < hull.size(); ++k) {
    if (hull[k].y() < hull[first].y() ||
        (hull[k].y() == hull[first].y() && hull[k].x() < hull[first].x())) {
      first = k;
    }
  }
  Matrix V(2, static_cast<Index>(hull.size()));
  for (size_t i = 0; i < hull.size(); ++i) {
    V.col(static_cast<Index>(i)) = hull[(first + i) % hull.size()];
  }
  return Polygon(V);
}

std::vector<Eigen::Vector2d> Polygon::vertex_list() const {
  std::vector<Eigen::Vector2d> v;
  for (Index k = 0; k < vertices_.cols(); ++k) v.emplace_back(vertices_.col(k));
  return v;
}

double Polygon::area() const {
  const Index K = vertices_.cols();
  if (K < 3) return 0.0;
  double twice = 0;
  for (Index k = 0; k < K; ++k) {
    const Index l = (k + 1) % K;
    twice += vertices_(0, k) * vertices_(1, l) - vertices_(0, l) * vertices_(1, k);
  }
  return 0.5 * twice;
}

bool Polygon::contains(VectorCRef x, double tol) const {
  check_size(x, 2, "x");
  check_finite(x, "x");
  if (!(tol >= 0)) throw InvalidArgument("tol", "expected a non-negative tolerance");
  const Index K = vertices_.cols();
  if (K == 0) return false;
  const Vec2 p = x;
  if (K == 1) return (p - Vec2(vertices_.col(0))).norm() <= tol;
  if (K == 2) {
    return segment_distance(p, vertices_.col(0), vertices_.col(1)) <= tol;
  }
  for (Index k = 0; k < K; ++k) {
    const Vec2 a = vertices_.col(k), b = vertices_.col((k + 1) % K);
    if (cross(a, b, p) < -tol * (b - a).norm()) return false;
  }
  return true;
}

Polyhedron Polygon::to_polyhedron() const {
  const Index K = vertices_.cols();
  if (K == 0)
    throw InvalidArgument("polygon", "expected at least one vertex, got an empty polygon");
  if (K == 1) return Polyhedron(Matrix(0, 2), Vector(0), Matrix::Identity(2, 2), vertices_.col(0));
  if (K == 2) {
    const Vec2 a = vertices_.col(0), b = vertices_.col(1);
    const Vec2 d = (b - a).normalized();
    const Vec2 nrm(d.y(), -d.x());
    Matrix H(2, 2);
    H.row(0) = d.transpose();
    H.row(1) = -d.transpose();
    Vector h(2);
    h << d.dot(b), -d.dot(a);
    return Polyhedron(H, h, nrm.transpose(), Vector::Constant(1, nrm.dot(a)));
  }
  Matrix H(K, 2);
  Vector h(K);
  for (Index k = 0; k < K; ++k) {
    const Vec2 a = vertices_.col(k), b = vertices_.col((k + 1) % K);
    const Vec2 e = b - a;
    // Counter-clockwise order: the interior is on the left, the outer normal is (e_y, −e_x).
    const Vec2 nrm = Vec2(e.y(), -e.x()).normalized();
    H.row(k) = nrm.transpose();
    h(k) = nrm.dot(a);
  }
  return Polyhedron(H, h);
}

Polygon Polyhedron::project_2d(Index i, Index j) const {
  if (i < 0 || i >= dim_) {
    throw InvalidArgument("i", "expected a coordinate index in [0, " + std::to_string(dim_) +
                                   "), got " + std::to_string(i));
  }
  if (j < 0 || j >= dim_) {
    throw InvalidArgument("j", "expected a coordinate index in [0, " + std::to_string(dim_) +
                                   "), got " + std::to_string(j));
  }
  if (i == j)
    throw InvalidArgument("j", "expected a coordinate different from i = " + std::to_string(i));

  LpSolver lp = detail::make_lp(*this);
  Vector c = Vector::Zero(dim_);
  // Support point of the projection in direction d (and its support value).
  auto support_point = [&](const Vec2& d, double& value) -> Vec2 {
    c(i) = d.x();
    c(j) = d.y();
    const LpResult r = lp.maximize(c);
    if (r.status == LpStatus::Infeasible) {
      throw InfeasibleError("Polyhedron::project_2d: the polyhedron is empty");
    }
    if (r.status == LpStatus::Unbounded) {
      std::ostringstream os;
      os << "expected a polyhedron whose projection onto coordinates (" << i << ", " << j
         << ") is bounded; it is unbounded in direction (" << d.x() << ", " << d.y() << ")";
      throw InvalidArgument("P", os.str());
    }
    if (r.status != LpStatus::Optimal) detail::throw_lp_error("Polyhedron::project_2d", r.status);
    value = r.objective;
    return Vec2(r.x(i), r.x(j));
  };

  // Eight directions around the circle give support points in counter-clockwise order.
  std::vector<Vec2> ring;
  double scale = 1.0;
  for (int k = 0; k < 8; ++k) {
    const double a = k * M_PI / 4;
    double value = 0;
    const Vec2 p = support_point(Vec2(std::cos(a), std::sin(a)), value);
    scale = std::max(scale, p.cwiseAbs().maxCoeff());
    ring.push_back(p);
  }
  // Tolerances relative to the size of the projection: a support value must exceed an edge's
  // offset by `eps` to create a vertex; points closer than `merge` are one point.
  const double eps = 1e-9 * scale;
  const double merge = 1e-8 * scale;
  std::vector<Vec2> clean;
  for (const Vec2& p : ring) {
    if (clean.empty() || (p - clean.back()).norm() > merge) clean.push_back(p);
  }
  while (clean.size() > 1 && (clean.front() - clean.back()).norm() <= merge) clean.pop_back();
  ring = clean;

  // Refine: an edge (a, b) of the current ring is a facet of the projection when the support
  // value in its outer normal equals its offset; otherwise the support point lies outside and is
  // inserted between a and b. Each insertion is a new vertex, so this terminates.
  size_t e = 0;
  int insertions = 0;
  constexpr int kMaxInsertions = 100000;
  while (ring.size() >= 2 && e < ring.size()) {
    if (progress_enabled()) {
      report_progress("projecting onto (x" + std::to_string(i + 1) + ", x" + std::to_string(j + 1) +
                      "): " + std::to_string(ring.size()) + " vertices so far");
    }
    const Vec2 a = ring[e], b = ring[(e + 1) % ring.size()];
    const Vec2 d = b - a;
    const Vec2 nrm = Vec2(d.y(), -d.x()).normalized();
    double value = 0;
    const Vec2 q = support_point(nrm, value);
    if (value > nrm.dot(a) + eps && (q - a).norm() > merge && (q - b).norm() > merge) {
      ring.insert(ring.begin() + static_cast<std::ptrdiff_t>(e) + 1, q);
      if (++insertions > kMaxInsertions) {
        throw NumericalError("Polyhedron::project_2d: no convergence after " +
                             std::to_string(kMaxInsertions) + " vertices");
      }
    } else {
      ++e;
    }
  }
  Matrix V(2, static_cast<Index>(ring.size()));
  for (size_t k = 0; k < ring.size(); ++k) V.col(static_cast<Index>(k)) = ring[k];
  return Polygon::convex_hull(V, merge);
}

}  // namespace trackmpc::sets
