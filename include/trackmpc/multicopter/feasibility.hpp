#pragma once
// Input feasibility (thrust and body rates) and speed limits of a motion primitive
// (theory.md F.1; Mueller, Hehn & D'Andrea, IEEE T-RO 2015, Sec. IV). Position constraints
// (the floor, half-spaces, boxes) are in collision.hpp.
#include <cstdint>

#include "trackmpc/multicopter/motion_primitive.hpp"
#include "trackmpc/multicopter/vehicle.hpp"

namespace trackmpc::multicopter {

/// Verdict of the conservative input-feasibility test. Every Infeasible* verdict is backed by
/// an exact witness (a time at which the limit is exceeded, or a bound that is attained);
/// Feasible is a proof (the bounds are conservative); Indeterminable means the bounds could not
/// decide before the sections became shorter than the minimum section: treat it as infeasible.
enum class InputFeasibility : std::uint8_t {
  Feasible,
  InfeasibleThrustHigh,  ///< f(t) > f_max somewhere
  InfeasibleThrustLow,   ///< f(t) < f_min somewhere
  InfeasibleRates,       ///< |ω_xy(t)| > ω_max at an evaluated time
  Indeterminable,        ///< undecided at the minimum section length (or invalid primitive)
};

/// "feasible", "infeasible: thrust high", ...
const char* to_string(InputFeasibility verdict) noexcept;

/// Mass-normalised thrust f = ‖s̈ − g‖ and the exact roll/pitch rate |ω_xy| =
/// ‖j − (z·j) z‖ / f (z = (s̈ − g)/f; Mellinger & Kumar 2011, theory F.2) at time t.
/// rate is +inf where f = 0.
void thrust_and_rate(const MotionPrimitive& primitive, const Vector3& gravity, double t,
                     double& thrust, double& rate) noexcept;

/// The input limits of a Vehicle, validated once, and the tests against them. Construction
/// validates (throws InvalidArgument); every check is real-time safe (noexcept, no allocation).
class FeasibilityChecker {
 public:
  /// min_section: Δt_min of F.1, the shortest section the recursion may examine, s.
  explicit FeasibilityChecker(const Vehicle& vehicle, double min_section = 0.02);

  /// Recursive conservative thrust/body-rate test of F.1, steps 1–5, with two changes to the
  /// reference implementation, both keeping it conservative:
  ///  * at the ends of every examined section the exact thrust AND the exact body rate are
  ///    evaluated first; a rate above ω_max there gives InfeasibleRates (the reference never
  ///    reports rates and ends in Indeterminable instead);
  ///  * the exact end checks run before the minimum-length test, so an exact violation found
  ///    on a short section is reported as such.
  /// An invalid primitive gives Indeterminable.
  InputFeasibility check_input(const MotionPrimitive& primitive) const noexcept;

  /// ‖v(t)‖ ≤ v_max on [0, T], exactly: ‖v‖² is a degree-8 polynomial whose maximum is at an
  /// end or a root of d‖v‖²/dt = 2 v·a (degree 7), found by real-root isolation. True when the
  /// vehicle has no speed limit (v_max = 0). False for an invalid primitive.
  bool check_velocity(const MotionPrimitive& primitive) const noexcept;

  const Vehicle& vehicle() const noexcept { return vehicle_; }
  double min_section() const noexcept { return min_section_; }

 private:
  Vehicle vehicle_;
  double min_section_;
};

/// max_t∈[0,T] ‖v(t)‖, exact up to root-finding tolerance (real-time safe). NaN if invalid.
double max_speed(const MotionPrimitive& primitive) noexcept;

}  // namespace trackmpc::multicopter
