#pragma once
// A flat-output trajectory (3-D position + yaw), its full states by differential flatness,
// dense-sampling limit checks against a Vehicle and time scaling to meet them (theory.md F.2:
// T → kT divides the d-th derivative by k^d).
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/multicopter/flatness.hpp"
#include "trackmpc/multicopter/piecewise_polynomial.hpp"
#include "trackmpc/multicopter/vehicle.hpp"

namespace trackmpc::multicopter {

/// Position piecewise polynomial plus either a constant yaw or a yaw piecewise polynomial
/// over the same segment durations.
class FlatTrajectory {
 public:
  FlatTrajectory() = default;
  /// Constant yaw (rad). Throws InvalidArgument for an empty position or a non-finite yaw.
  explicit FlatTrajectory(PiecewisePolynomial position, double yaw = 0.0);
  /// Yaw polynomial (degree ≥ 2 for a continuous ψ̈ is not required) over the same durations.
  /// Throws DimensionError / InvalidArgument if the segment counts or durations differ.
  FlatTrajectory(PiecewisePolynomial position, PiecewisePolynomial1 yaw);

  const PiecewisePolynomial& position() const noexcept { return position_; }
  const PiecewisePolynomial1& yaw() const noexcept { return yaw_; }
  bool has_yaw_trajectory() const noexcept { return !yaw_.empty(); }
  double constant_yaw() const noexcept { return constant_yaw_; }
  double total_duration() const noexcept { return position_.total_duration(); }

  /// Flat outputs at time t (clamped to [0, total]). Real-time safe.
  void flat_output(double t, FlatOutput& out) const noexcept;
  /// Full state at t by flat_state() (theory.md F.2). Real-time safe.
  Status state(double t, const Vehicle& vehicle, FlatState& out) const noexcept;
  /// T → kT for position and yaw (k > 0). Throws InvalidArgument otherwise.
  void scale_time(double k);

  /// States sampled at rate_hz from 0 to the end (the end included). Allocates.
  struct Samples {
    Vector time;
    std::vector<FlatOutput> outputs;
    std::vector<FlatState> states;
  };
  Samples sample(double rate_hz, const Vehicle& vehicle) const;

 private:
  PiecewisePolynomial position_;
  PiecewisePolynomial1 yaw_;
  double constant_yaw_ = 0.0;
};

/// Yaw that follows the direction of travel: the heading at every knot is atan2 of the
/// horizontal velocity there (or, where it is below min_speed — e.g. the rest ends — of the
/// horizontal chord to the neighbouring waypoints), unwrapped to a continuous angle, then
/// joined by the 1-D minimum-derivative trajectory of the given order over the same durations
/// at rest at both ends. Between knots yaw is smooth but only approximately the heading.
/// Allocates; throws InvalidArgument for an empty position or order < 1.
PiecewisePolynomial1 heading_yaw(const PiecewisePolynomial& position, int order = 4,
                                 double min_speed = 1e-3);

/// The result of a dense-sampling limit check.
struct LimitReport {
  Status status = Status::NotSetUp;  ///< Ok; Singular if a sample was singular (then infeasible)
  bool feasible = false;             ///< every sample within the vehicle's limits
  double min_thrust = 0;             ///< m/s²
  double max_thrust = 0;             ///< m/s²
  double max_tilt_rate = 0;  ///< max ‖(ω_x, ω_y)‖, rad/s (the Vehicle's omega_max limit)
  double max_yaw_rate = 0;   ///< max |ω_z|, rad/s (reported, not limited)
  double max_speed = 0;      ///< m/s (limited only if vehicle.v_max > 0)
  double worst_time = 0;     ///< time of the largest violation (or the tightest margin), s
  int samples = 0;
};

/// Samples the trajectory at samples_per_segment equally spaced times per segment (segment ends
/// included) and checks f_min ≤ f ≤ f_max, ‖(ω_x, ω_y)‖ ≤ omega_max and, if v_max > 0, the speed.
/// Only the samples are checked: a violation strictly between samples can be missed.
/// time_scale k evaluates the trajectory as if scaled by T → kT without modifying it.
/// Real-time safe.
LimitReport check_limits(const FlatTrajectory& trajectory, const Vehicle& vehicle,
                         int samples_per_segment = 50, double time_scale = 1.0) noexcept;

struct TimeScalingSettings {
  int samples_per_segment = 50;  ///< dense sampling of check_limits
  double tolerance = 1e-3;       ///< relative bracket width on k at which bisection stops
  bool allow_speed_up = true;    ///< also shrink (k < 1) a trajectory that is already feasible
  int max_doublings = 40;        ///< bracketing steps
};

struct TimeScalingResult {
  Status status = Status::NotSetUp;  ///< Ok or PrimalInfeasible (no k made it feasible)
  double factor = 1.0;               ///< the k applied (T → kT)
  LimitReport report;                ///< limits of the scaled trajectory
};

/// Finds (by bracketing and bisection) the smallest k, to the relative tolerance, for which the
/// scaled trajectory passes check_limits, and applies it. The returned trajectory is verified
/// feasible at the samples; smallest assumes feasibility is monotone in k near the boundary.
/// Throws InvalidArgument for an invalid vehicle, InfeasibleError if hover itself violates the
/// thrust limits (f_min > ‖g‖ or f_max < ‖g‖: no k can help).
TimeScalingResult scale_to_limits(FlatTrajectory& trajectory, const Vehicle& vehicle,
                                  const TimeScalingSettings& settings = {});

}  // namespace trackmpc::multicopter
