#pragma once
// The constraint set Z of the seed's eq. (2): (x(k), u(k)) ∈ Z, a compact polyhedron with a
// non-empty interior. Z is a box on x and u, optionally intersected with a general polytope
// H_x x + H_u u <= h. Set-up code (allocates, throws).
#include "trackmpc/core/types.hpp"

namespace trackmpc::mpc {

/// Z = {(x,u) : x_min <= x <= x_max, u_min <= u <= u_max, H_x x + H_u u <= h}.
///
/// Box bounds must be finite (Z compact, as theory.md assumes: the invariant sets and the
/// feasible-set projections need it). The seed assumes (0,0) ∈ Z; here (0,0), or the interior
/// point `center` when one is given, must lie strictly inside Z. That point is also the centre
/// about which Z is scaled to Z_s = center + λ(Z − center) (λ = 0.99 by default), so that
/// Z_s lies in the interior of Z as the seed requires for eq. (5).
struct Constraints {
  Vector x_min, x_max;  ///< state bounds, size n (finite)
  Vector u_min, u_max;  ///< input bounds, size m (finite)
  Matrix H_x;           ///< optional polytope rows (q x n); 0 rows when unused
  Matrix H_u;           ///< optional polytope rows (q x m)
  Vector h;             ///< optional polytope right-hand side (size q)
  Vector center;        ///< optional interior point (x_c; u_c) of size n+m; empty means (0,0)

  /// The box Z = {x_min <= x <= x_max, u_min <= u <= u_max}.
  static Constraints box(const Vector& x_min, const Vector& x_max, const Vector& u_min,
                         const Vector& u_max);
  /// The symmetric box ‖x‖_∞ <= x_max, ‖u‖_∞ <= u_max (the seed's example: 5 and 0.3).
  static Constraints symmetric_box(Index n, double x_max, Index m, double u_max);

  Index n() const { return x_min.size(); }
  Index m() const { return u_min.size(); }
  Index n_general() const { return h.size(); }
  /// Rows of the stacked description H_z (x;u) <= h_z: 2n + 2m box rows, then the general rows.
  Index n_rows() const { return 2 * n() + 2 * m() + n_general(); }

  /// Throws DimensionError / InvalidArgument (argument "constraints.<field>") unless the sizes
  /// fit (n, m), all data are finite, x_min < x_max and u_min < u_max, and the centre ((0,0) or
  /// `center`) lies strictly inside Z, which proves a non-empty interior. An empty box
  /// (x_min > x_max) is reported as "empty"; when (0,0) lies outside Z, Z is tested for
  /// emptiness (an LP) and reported as "empty" if it is, else asked to contain the origin.
  void validate(Index n, Index m) const;
  /// True if no (x, u) satisfies every row (an LP over the stacked rows; allocates).
  bool is_empty() const;

  /// The centre (x_c; u_c): `center` or zeros.
  Vector center_point() const;
  /// Stacked rows H_z (x;u) <= h_z: [I 0; -I 0; 0 I; 0 -I; H_x H_u] and [x_max; -x_min; ...].
  void stacked(Matrix& H_z, Vector& h_z) const;
  /// center + λ(Z − center), λ ∈ (0, 1].
  Constraints scaled(double lambda) const;
  /// True if (x, u) ∈ Z up to `tol` (any size mismatch gives false).
  bool contains(const Vector& x, const Vector& u, double tol = 1e-9) const;
};

}  // namespace trackmpc::mpc
