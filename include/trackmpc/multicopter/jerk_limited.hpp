#pragma once
// Time-optimal, jerk-limited point-to-point motion from rest to rest (the "seven-segment" or
// S-curve profile; Kröger, "On-Line Trajectory Generation in Robotic Systems", Springer 2010,
// ch. 4; the benchmark peer is ruckig: Berscheid & Kröger, "Jerk-limited real-time trajectory
// generation with arbitrary target states", RSS 2021, which also synchronises all axes to the
// slowest one).
//
// Per axis, with |v| ≤ v_max, |a| ≤ a_max, |j| ≤ j_max, the minimum-time motion over a distance
// D applies the jerk sequence (+j, 0, −j, 0, −j, 0, +j) for the durations
// (t_j, t_a, t_j, t_v, t_j, t_a, t_j): t_a > 0 only when the acceleration limit is reached,
// t_v > 0 only when the velocity limit is reached. Several axes arrive together: the motion
// lasts the longest axis's minimum time T, and every other axis runs its own time-optimal profile
// slowed by the factor k = T_axis / T (velocity scales by k, acceleration by k², jerk by k³, so
// its limits still hold and it still starts and ends at rest).
#include <array>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"

namespace trackmpc::multicopter {

/// Limits of one axis (all > 0 and finite).
struct JerkLimits {
  double v_max = 1.0;  ///< m/s
  double a_max = 1.0;  ///< m/s²
  double j_max = 1.0;  ///< m/s³
};

/// State of one axis at a time.
struct AxisState {
  double p = 0.0;  ///< m
  double v = 0.0;  ///< m/s
  double a = 0.0;  ///< m/s²
  double j = 0.0;  ///< m/s³ (the jerk applied on the segment that contains t)
};

/// One axis, rest to rest, time-optimal. Planning and evaluation are real-time safe: noexcept,
/// no allocation, a Status instead of exceptions.
class JerkLimitedAxis {
 public:
  /// Plans the minimum-time motion from p0 to p1 (both at rest). Returns Status::InvalidInput
  /// (and valid() == false) if a position is NaN/Inf or a limit is not a finite positive number;
  /// otherwise Status::Ok. p0 == p1 gives the zero-duration profile.
  Status plan(double p0, double p1, const JerkLimits& limits) noexcept;

  /// Slows the planned motion down to last `duration` ≥ minimum_duration() by time scaling.
  /// Status::InvalidInput if not planned, or duration is NaN/Inf or shorter than the minimum
  /// (beyond a relative 1e-12); Status::Ok otherwise.
  Status stretch(double duration) noexcept;

  bool valid() const noexcept { return valid_; }
  /// The time-optimal duration found by plan() (s).
  double minimum_duration() const noexcept { return t_opt_; }
  /// The duration after stretch() (equal to minimum_duration() until then) (s).
  double duration() const noexcept { return duration_; }
  /// The seven segment durations of the time-optimal profile (before stretching).
  const std::array<double, 7>& segment_durations() const noexcept { return dt_; }
  /// Which limits the time-optimal profile reaches.
  bool reaches_velocity_limit() const noexcept { return dt_[3] > 0.0; }
  bool reaches_acceleration_limit() const noexcept { return dt_[1] > 0.0; }

  /// The state at time t (s). Before 0 the axis rests at p0, after duration() at p1: the
  /// motion is defined on the whole time line. Status::InvalidInput if not planned or t is NaN.
  Status evaluate(double t, AxisState& out) const noexcept;

 private:
  bool valid_ = false;
  double p0_ = 0.0, p1_ = 0.0;
  double t_opt_ = 0.0, duration_ = 0.0, scale_ = 1.0;  // scale_ = t_opt_ / duration_
  std::array<double, 7> dt_{};                         // segment durations (time-optimal)
  std::array<double, 8> t0_{};                         // segment start times (time-optimal)
  std::array<double, 7> jerk_{};                       // signed jerk of each segment
  std::array<double, 8> p_{}, v_{}, a_{};              // state at each segment start
};

/// Three axes, rest to rest, arriving together in minimum time.
class JerkLimitedTrajectory {
 public:
  /// Plans from p0 to p1 with per-axis limits. Status::InvalidInput for NaN/Inf positions or
  /// non-positive limits (valid() == false afterwards); Status::Ok otherwise.
  Status plan(const Vector3& p0, const Vector3& p1,
              const std::array<JerkLimits, 3>& limits) noexcept;
  /// The same limits on every axis.
  Status plan(const Vector3& p0, const Vector3& p1, const JerkLimits& limits) noexcept;

  bool valid() const noexcept { return valid_; }
  /// Minimum time in which all three axes arrive (s).
  double duration() const noexcept { return duration_; }
  /// The axis whose own minimum time is the duration (0, 1 or 2).
  int limiting_axis() const noexcept { return limiting_axis_; }
  const JerkLimitedAxis& axis(int k) const noexcept { return axes_[static_cast<std::size_t>(k)]; }

  /// Position, velocity, acceleration and jerk at time t (rest outside [0, duration()]).
  Status evaluate(double t, Vector3& p, Vector3& v, Vector3& a, Vector3& j) const noexcept;

 private:
  bool valid_ = false;
  double duration_ = 0.0;
  int limiting_axis_ = 0;
  std::array<JerkLimitedAxis, 3> axes_{};
};

}  // namespace trackmpc::multicopter
