#pragma once
// Hard position constraints on a motion primitive over its whole duration [0, T]: half-spaces
// (the floor, walls, a convex flight volume) and axis-aligned boxes (obstacles to avoid, or an
// arena to stay inside). The tests are exact up to root-finding tolerance and, where a
// tolerance matters, err towards "not collision-free". Touching counts as a violation.
#include <vector>

#include "trackmpc/multicopter/motion_primitive.hpp"

namespace trackmpc::multicopter {

/// The allowed side {s : normalᵀ(s − point) > 0}. normal need not be unit length.
struct HalfSpace {
  Vector3 point = Vector3::Zero();
  Vector3 normal = Vector3::UnitZ();
  /// Throws InvalidArgument (naming `name`) on non-finite data or a zero normal.
  void validate(const char* name = "HalfSpace") const;
};

/// The floor z = height, allowed side z > height.
inline HalfSpace floor_plane(double height = 0.0) {
  return HalfSpace{Vector3(0.0, 0.0, height), Vector3::UnitZ()};
}

/// The closed axis-aligned box [lower, upper].
struct Box {
  Vector3 lower = Vector3::Zero();
  Vector3 upper = Vector3::Zero();
  bool contains(const Vector3& p) const noexcept {
    return (p.array() >= lower.array()).all() && (p.array() <= upper.array()).all();
  }
  /// Throws InvalidArgument (naming `name`) unless lower <= upper elementwise and finite.
  void validate(const char* name = "Box") const;
};

/// normalᵀ(s(t) − point) > 0 for all t in [0, T] (F.1 "position/plane test"): the minimum of
/// the quintic nᵀ(s − p) at t = 0, T and the real roots of its derivative (the quartic
/// nᵀṡ) is positive. Most cases are decided first, exactly, by the Bernstein enclosure of the
/// quintic on [0, T] (all Bernstein coefficients positive proves it). Real-time safe. False
/// for an invalid primitive or non-finite data.
bool stays_in_half_space(const MotionPrimitive& primitive, const HalfSpace& half_space) noexcept;

/// The minimum over [0, T] of normalᵀ(s(t) − point) (NaN if the primitive is invalid).
double min_half_space_distance(const MotionPrimitive& primitive,
                               const HalfSpace& half_space) noexcept;

/// True if s(t) never touches the closed box for t in [0, T]. Exact: the primitive is split at
/// the extrema of every axis into pieces on which each axis is monotone; on such a piece the
/// times with s_k in [lower_k, upper_k] form one interval per axis (bracketed roots), and the
/// pieces collide iff the three intervals intersect. The box is inflated by 1e-9 (1 + |bound|)
/// m so that a grazing contact lost to rounding still counts. A Bernstein enclosure per axis
/// accepts most far-away boxes without root finding. Real-time safe.
bool avoids_box(const MotionPrimitive& primitive, const Box& box) noexcept;

/// True if lower < s(t) < upper on every axis for all t in [0, T] (per-axis extrema). Real-time
/// safe.
bool stays_inside_box(const MotionPrimitive& primitive, const Box& box) noexcept;

/// A set of position constraints: stay in every half-space, stay inside the optional arena,
/// avoid every obstacle box. Build and validate at set-up; checks are real-time safe.
struct Environment {
  std::vector<HalfSpace> half_spaces;  ///< e.g. floor_plane(0.0)
  std::vector<Box> obstacles;          ///< boxes to avoid
  bool has_arena = false;              ///< if true, the primitive must stay inside `arena`
  Box arena;
  /// Throws InvalidArgument naming the offending element ("Environment.obstacles[2]", ...).
  void validate() const;
};

/// Which constraint of an Environment a primitive violates first (checked in this order).
enum class CollisionVerdict : std::uint8_t { Free, HalfSpace, Arena, Obstacle, InvalidPrimitive };

const char* to_string(CollisionVerdict verdict) noexcept;

/// Checks half-spaces, then the arena, then the obstacles; returns the first violation.
/// Real-time safe (reads the vectors, never resizes them).
CollisionVerdict check_collision(const MotionPrimitive& primitive,
                                 const Environment& environment) noexcept;

}  // namespace trackmpc::multicopter
