#include "mpc/projection.hpp"

#include <cmath>
#include <vector>

#include "trackmpc/core/error.hpp"
#include "trackmpc/sets/lp_solver.hpp"

namespace trackmpc::mpc::detail {

sets::Polygon project_2d(const sets::Polyhedron& P, Index i, Index j) {
  using Vec2 = Eigen::Vector2d;
  const Index dim = P.dim();
  sets::LpSolver lp;
  lp.load(P.H(), P.h(), P.H_eq(), P.h_eq());
  Vector c = Vector::Zero(dim);
  auto support_point = [&](const Vec2& d, double& value) -> Vec2 {
    c.setZero();
    c(i) = d.x();
    c(j) = d.y();
    const sets::LpResult r = lp.maximize(c);
    if (r.status == sets::LpStatus::Infeasible) {
      throw InfeasibleError("feasible set projection: the set is empty");
    }
    if (r.status == sets::LpStatus::Unbounded) {
      throw InvalidArgument("constraints", "the feasible set's projection is unbounded");
    }
    if (r.status != sets::LpStatus::Optimal) {
      throw NumericalError("feasible set projection: LP " + std::string(sets::to_string(r.status)));
    }
    value = d.x() * r.x(i) + d.y() * r.x(j);
    return Vec2(r.x(i), r.x(j));
  };
  std::vector<Vec2> ring;
  double scale = 1.0;
  for (int k = 0; k < 8; ++k) {
    const double a = k * M_PI / 4;
    double value = 0;
    const Vec2 p = support_point(Vec2(std::cos(a), std::sin(a)), value);
    scale = std::max(scale, p.cwiseAbs().maxCoeff());
    ring.push_back(p);
  }
  const double eps = 1e-9 * scale, merge = 1e-8 * scale;
  std::vector<Vec2> clean;
  for (const Vec2& p : ring) {
    if (clean.empty() || (p - clean.back()).norm() > merge) clean.push_back(p);
  }
  while (clean.size() > 1 && (clean.front() - clean.back()).norm() <= merge) clean.pop_back();
  ring = clean;
  std::size_t e = 0;
  int insertions = 0;
  while (ring.size() >= 2 && e < ring.size()) {
    const Vec2 a = ring[e], b = ring[(e + 1) % ring.size()];
    const Vec2 d = b - a;
    const Vec2 nrm = Vec2(d.y(), -d.x()).normalized();
    double value = 0;
    const Vec2 q = support_point(nrm, value);
    if (value > nrm.dot(a) + eps && (q - a).norm() > merge && (q - b).norm() > merge) {
      ring.insert(ring.begin() + static_cast<std::ptrdiff_t>(e) + 1, q);
      if (++insertions > 10000) throw NumericalError("feasible set projection: no convergence");
    } else {
      ++e;
    }
  }
  // The ring is counter-clockwise (support points of increasing normal angle). Drop points
  // that are collinear with their neighbours (sets::Polygon::convex_hull dropped a true vertex
  // of a thin rectangle here), then start at the lowest-leftmost vertex.
  bool changed = true;
  while (changed && ring.size() > 2) {
    changed = false;
    for (std::size_t k = 0; k < ring.size() && ring.size() > 2; ++k) {
      const Vec2& p0 = ring[(k + ring.size() - 1) % ring.size()];
      const Vec2& p1 = ring[k];
      const Vec2& p2 = ring[(k + 1) % ring.size()];
      const Vec2 u = p1 - p0, w = p2 - p1;
      const double cross = u.x() * w.y() - u.y() * w.x();
      if ((p1 - p0).norm() <= merge || std::abs(cross) <= eps * std::max(u.norm(), w.norm())) {
        ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(k));
        changed = true;
        break;
      }
    }
  }
  std::size_t start = 0;
  for (std::size_t k = 1; k < ring.size(); ++k) {
    if (ring[k].y() < ring[start].y() - merge ||
        (std::abs(ring[k].y() - ring[start].y()) <= merge && ring[k].x() < ring[start].x())) {
      start = k;
    }
  }
  Matrix V(2, static_cast<Index>(ring.size()));
  for (std::size_t k = 0; k < ring.size(); ++k) {
    V.col(static_cast<Index>(k)) = ring[(start + k) % ring.size()];
  }
  return sets::Polygon(V);
}

}  // namespace trackmpc::mpc::detail
