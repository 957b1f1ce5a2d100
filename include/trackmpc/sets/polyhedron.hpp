#pragma once
// Convex polyhedra in H-representation and convex polygons (exact 2-D projections).
//
//   P = { x ∈ R^n : H x ≤ h,  H_eq x = h_eq }
//
// Used for the constraint sets Z, X, U, terminal sets X_f(r) = x_r ⊕ O_∞ and Γ = O^w_{∞,λ}
// (theory.md A.2, B.4) and for the feasible sets X_N drawn in the seed's figures (projections,
// B.3). Every operation is set-up code: it allocates, validates its arguments (throwing
// DimensionError/InvalidArgument naming the argument) and solves LPs with LpSolver where needed.
//
// Tolerances: LPs run with LpSettings defaults (Clp primal/dual tolerance 1e-9). Functions with a
// `tol` argument compare LP values with it in the units of the rows as stored; remove_redundant()
// normalises every row to unit Euclidean norm, so afterwards a tolerance is a distance in x.
#include <vector>

#include "trackmpc/core/types.hpp"

namespace trackmpc::sets {

class Polygon;

/// Centre and radius of the largest Euclidean ball inside a polyhedron (within its affine hull
/// when there are equalities).
struct ChebyshevBall {
  Vector center;
  double radius = 0;  ///< +inf when the polyhedron contains arbitrarily large balls
};

class Polyhedron {
 public:
  /// The whole space R^0 (a placeholder; assign a real polyhedron before use).
  Polyhedron() = default;
  /// {x : H x ≤ h}. Throws DimensionError (h.size() != H.rows()) or InvalidArgument (NaN/Inf).
  Polyhedron(MatrixCRef H, VectorCRef h);
  /// {x : H x ≤ h, H_eq x = h_eq}; H and H_eq must have the same number of columns (a 0x0 H or
  /// H_eq means none of that kind).
  Polyhedron(MatrixCRef H, VectorCRef h, MatrixCRef H_eq, VectorCRef h_eq);

  /// R^dim (no constraints).
  static Polyhedron universe(Index dim);
  /// {x : lower ≤ x ≤ upper}; infinite bounds give no row. Throws unless lower ≤ upper.
  static Polyhedron box(VectorCRef lower, VectorCRef upper);
  /// P1 × P2 = {(x1, x2) : x1 ∈ P1, x2 ∈ P2}.
  static Polyhedron cartesian_product(const Polyhedron& P1, const Polyhedron& P2);

  Index dim() const noexcept { return dim_; }
  /// Number of inequality rows.
  Index num_constraints() const noexcept { return H_.rows(); }
  Index num_equalities() const noexcept { return H_eq_.rows(); }
  const Matrix& H() const noexcept { return H_; }
  const Vector& h() const noexcept { return h_; }
  const Matrix& H_eq() const noexcept { return H_eq_; }
  const Vector& h_eq() const noexcept { return h_eq_; }

  /// P ∩ other (rows stacked; same dimension required).
  Polyhedron intersect(const Polyhedron& other) const;
  /// {x ∈ R^k : M x + t ∈ P} for any dim()×k matrix M.
  Polyhedron affine_preimage(MatrixCRef M, VectorCRef t) const;
  /// {M x + t : x ∈ P} for an invertible dim()×dim() M. Throws InvalidArgument if M is singular
  /// (reciprocal condition number below 1e-12); use project_2d()/project() for projections.
  Polyhedron affine_image(MatrixCRef M, VectorCRef t) const;
  /// P + t = {x + t : x ∈ P}.
  Polyhedron translate(VectorCRef t) const;
  /// center + lambda·(P − center), lambda > 0 (theory.md A.2 uses λZ with center 0).
  Polyhedron scale(double lambda, VectorCRef center) const;
  /// lambda·P (scaling about the origin).
  Polyhedron scale(double lambda) const;

  /// True if H x ≤ h + tol and |H_eq x − h_eq| ≤ tol (componentwise; no LP). Throws on size.
  bool contains(VectorCRef x, double tol = 1e-9) const;
  /// True if no point satisfies the constraints (one LP).
  bool is_empty() const;
  /// True if P is bounded (2·dim LPs; an empty P counts as bounded).
  bool is_bounded() const;
  /// Largest inscribed ball (one LP). Throws InfeasibleError if P is empty.
  ChebyshevBall chebyshev_center() const;
  /// sup { dᵀx : x ∈ P }: +inf if unbounded in d, −inf if P is empty (one LP).
  double support(VectorCRef direction) const;
  /// Support values for every column of `directions` (dim()×k), sharing one warm-started LP.
  Vector support_all(MatrixCRef directions) const;

  /// The same set with every inequality row normalised to unit norm, zero rows and duplicated
  /// rows dropped and redundant rows removed: row i goes if max { H_i x : other kept rows,
  /// H_i x ≤ h_i + 1 } ≤ h_i + tol (one LP per row). Equalities are kept (normalised, zero and
  /// duplicated rows dropped). An empty P becomes the canonical empty set {x_1 ≤ −1, −x_1 ≤ −1}.
  Polyhedron remove_redundant(double tol = 1e-9) const;

  /// P ⊆ other: support_P(G_i) ≤ g_i + tol·‖G_i‖ for every row of other (and both directions of
  /// its equalities). An empty P is a subset of anything. Throws DimensionError.
  bool is_subset_of(const Polyhedron& other, double tol = 1e-7) const;
  /// Mutual inclusion.
  bool equals(const Polyhedron& other, double tol = 1e-7) const;

  /// Exact projection onto coordinates (i, j) as a convex polygon, counter-clockwise: support
  /// points in 8 directions, then every edge's outer normal is tested with one more LP and a new
  /// support point is inserted until every edge is a facet (exact to LP tolerance). Throws
  /// InfeasibleError if P is empty and InvalidArgument if the projection is unbounded.
  Polygon project_2d(Index i, Index j) const;
  /// Vertices (2xK, counter-clockwise) of a bounded 2-D polyhedron (= project_2d(0, 1)).
  Matrix vertices_2d() const;
  /// Projection onto the coordinates `coords` (in that order) by Fourier–Motzkin elimination of
  /// the other coordinates, with remove_redundant() after each eliminated variable; equalities
  /// are used for substitution first. Exact, but its cost can grow quickly with the number of
  /// eliminated variables: for figures in the plane prefer project_2d().
  Polyhedron project(const std::vector<Index>& coords) const;

 private:
  Index dim_ = 0;
  Matrix H_{0, 0};
  Vector h_;
  Matrix H_eq_{0, 0};
  Vector h_eq_;
};

/// A convex polygon given by its vertices in counter-clockwise order (2xK). K = 1 (a point) and
/// K = 2 (a segment) are allowed.
class Polygon {
 public:
  Polygon() = default;
  /// Takes vertices already in counter-clockwise convex position (not checked beyond shape and
  /// finiteness); use convex_hull() for arbitrary points.
  explicit Polygon(MatrixCRef vertices);
  /// Convex hull of the columns of `points` (2xK), counter-clockwise, starting with the lowest
  /// (then leftmost) vertex; only strict vertices are kept (Andrew's monotone chain with an exact
  /// orientation test). Points closer than `tol` are merged, and a vertex within `tol` of the
  /// segment joining its neighbours is dropped (the closest first); a vertex farther than `tol`
  /// from that segment is always kept. Duplicates and points on edges are allowed.
  static Polygon convex_hull(MatrixCRef points, double tol = 1e-9);

  /// 2xK, counter-clockwise, starting with the lowest-leftmost vertex.
  const Matrix& vertices() const noexcept { return vertices_; }
  /// The vertices as a list of 2-vectors.
  std::vector<Eigen::Vector2d> vertex_list() const;
  Index num_vertices() const noexcept { return vertices_.cols(); }
  /// Shoelace area (0 for fewer than 3 vertices).
  double area() const;
  /// True if x lies in the polygon up to `tol` (distance along edge normals).
  bool contains(VectorCRef x, double tol = 1e-9) const;
  /// The polygon as {x : H x ≤ h} with one unit-norm row per edge (a segment gets one equality
  /// and two inequalities, a point two equalities). Throws InvalidArgument when empty.
  Polyhedron to_polyhedron() const;

 private:
  Matrix vertices_{2, 0};
};

}  // namespace trackmpc::sets
