#pragma once
// Hard (certified) collision checks of piecewise polynomials against half-spaces and
// axis-aligned boxes, by Bernstein-basis subdivision.
//
// On [a, b] a polynomial equals Σ b_i B_i,n(u) in the Bernstein basis; it lies in the convex
// hull of its coefficients (min b_i ≤ p ≤ max b_i) and the first and last coefficients are its
// end values. Subdividing at the midpoint (de Casteljau) shrinks the hull to the curve
// quadratically. So:
//   - "free" is certified: every sub-interval was proven clear by its hull (up to the rounding
//     of the conversion, ~1e-15 relative);
//   - a reported violation at `time` is a real point of the curve that violates (an end value);
//   - if neither is decided on a sub-interval of length below the resolution, the check reports
//     "not free" without a violation point (the curve grazes the boundary within `tolerance`).
#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/multicopter/collision.hpp"
#include "trackmpc/multicopter/piecewise_polynomial.hpp"

namespace trackmpc::multicopter {

struct CollisionCheckSettings {
  double tolerance = 1e-9;  ///< m: a hull within this of the boundary counts as touching
  int max_depth = 30;       ///< bisections per segment (resolution T_i / 2^max_depth)
};

struct CollisionResult {
  Status status = Status::NotSetUp;  ///< Ok, or InvalidInput (empty, non-finite, degree > 23)
  bool free = false;                 ///< certified: no point of the trajectory violates
  bool violation_found = false;      ///< a real violating point was found, at `time`
  double time = 0.0;                 ///< s, first violating (or grazing) time found
};

/// Does p(t) stay in the closed half-space {x : normalᵀx ≤ offset} for all t? A point with
/// normalᵀp − offset > 0 violates; values in (0, tolerance] are not certified free. Real-time safe.
CollisionResult check_half_space(const PiecewisePolynomial& trajectory, const Vector3& normal,
                                 double offset,
                                 const CollisionCheckSettings& settings = {}) noexcept;

/// Does p(t) stay inside the box lower ≤ x ≤ upper (componentwise) for all t? Real-time safe.
CollisionResult check_inside_box(const PiecewisePolynomial& trajectory, const Vector3& lower,
                                 const Vector3& upper,
                                 const CollisionCheckSettings& settings = {}) noexcept;

/// Does p(t) avoid the closed obstacle box lower ≤ x ≤ upper for all t? Free is certified by a
/// separating axis of each sub-arc's Bernstein bounding box; a violation is a curve point
/// inside the box. Real-time safe.
CollisionResult check_outside_box(const PiecewisePolynomial& trajectory, const Vector3& lower,
                                  const Vector3& upper,
                                  const CollisionCheckSettings& settings = {}) noexcept;

/// The same checks with the motion-primitive layer's types (collision.hpp). HalfSpace's allowed
/// side is {x : normalᵀ(x − point) > 0}; it is checked as the closed (−normal)ᵀx ≤ −normalᵀpoint,
/// so a curve that touches the plane exactly at a sub-interval end may be reported free (the
/// primitive tests count touching as a violation). Box is the closed [lower, upper].
CollisionResult check_half_space(const PiecewisePolynomial& trajectory, const HalfSpace& half_space,
                                 const CollisionCheckSettings& settings = {}) noexcept;
CollisionResult check_inside_box(const PiecewisePolynomial& trajectory, const Box& box,
                                 const CollisionCheckSettings& settings = {}) noexcept;
CollisionResult check_outside_box(const PiecewisePolynomial& trajectory, const Box& box,
                                  const CollisionCheckSettings& settings = {}) noexcept;

}  // namespace trackmpc::multicopter
