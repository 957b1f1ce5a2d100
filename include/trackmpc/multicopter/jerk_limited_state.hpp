#pragma once
// Time-optimal jerk-limited motion between arbitrary states (position, velocity, acceleration at
// start and target), per axis and synchronised over three axes. The general case of
// jerk_limited.hpp (rest to rest); the problem and the two-step method are those of Berscheid &
// Kröger, "Jerk-limited real-time trajectory generation with arbitrary target states", RSS 2021
// (arXiv 2105.04830): step 1 finds every axis's minimum duration and the intervals of durations
// it cannot realise ("blocked intervals"), the synchronised duration is the smallest one all
// axes can realise, step 2 finds for every other axis a profile of exactly that duration.
//
// A profile is seven phases of constant jerk in {−j_max, 0, +j_max} (step 2 may lower the jerk
// of a three-ramp profile). In step 1 the candidates are the extremals of the minimum-time
// problem (Pontryagin: the jerk is bang-bang with at most two switches off the constraint arcs
// a = ±a_max, v = v_max/v_min, so the acceleration goes up-down-up or down-up-down):
//   - VEL: time-optimal acceleration change to (v_max, 0), cruise, time-optimal change to the
//     target velocity and acceleration (closed form);
//   - no cruise, acceleration up-down-up with plateaus at +a_max (ACC0) and/or −a_max (ACC1) or
//     neither (NONE): one unknown after the velocity equation is eliminated, the position
//     equation a quartic in it (a quadratic for both plateaus) with closed-form coefficients,
//     its roots isolated in the Bernstein basis and polished by Newton on the exact residual;
// and each mirrored (down-up-down, v_min). Every candidate is integrated and checked against
// all limits and the target; the minimum over the valid ones is the duration. See
// docs/multicopter_trajectories.md for the derivation and how optimality is tested.
//
// A start outside the limits (|a0| > a_max, v0 outside [v_min, v_max], or a velocity that must
// leave them while the acceleration is brought to zero) is first braked into them by at most two
// phases (full jerk against the violation, then the acceleration held at its limit; Berscheid &
// Kröger 2021, section on braking), and the time-optimal profile starts where the brake ends;
// every duration of an axis (minimum, blocked intervals, plan_duration) then includes the brake.
//
// Real-time contract: plan(), plan_duration() and evaluate() are noexcept, never allocate and
// return a Status; the reason of a failure is verdict().
#include <array>
#include <cstdint>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/multicopter/jerk_limited.hpp"

namespace trackmpc::multicopter {

/// Limits of one axis: v_min ≤ v ≤ v_max (v_min < v_max, v_min ≤ 0 ≤ v_max), |a| ≤ a_max,
/// |j| ≤ j_max (a_max, j_max ≥ 0 and finite; 0 freezes the acceleration).
struct StateLimits {
  double v_max = 1.0;   ///< m/s
  double v_min = -1.0;  ///< m/s
  double a_max = 1.0;   ///< m/s²
  double j_max = 1.0;   ///< m/s³
};

/// Position, velocity and acceleration of one axis.
struct KinematicState {
  double p = 0.0;  ///< m
  double v = 0.0;  ///< m/s
  double a = 0.0;  ///< m/s²
};

/// Why a plan failed (Ok when it did not).
enum class JerkVerdict : std::uint8_t {
  Ok,
  InvalidInput,        ///< a state or a duration is NaN/Inf
  InvalidLimits,       ///< a limit is NaN/Inf/negative, or not v_min ≤ 0 ≤ v_max, v_min < v_max
  StartOutsideLimits,  ///< outside the limits and no brake is possible (j_max = 0 or a_max = 0)
  TargetOutsideLimits,  ///< the same for the target (it cannot be reached from inside the limits)
  Unreachable,          ///< within the limits but no profile reaches the target (e.g. j_max = 0)
  DurationBlocked,      ///< plan_duration(): shorter than the minimum or in a blocked interval
  NoProfileFound,       ///< plan_duration(): a feasible duration for which no profile was found
};

/// A short, stable, human-readable name.
const char* to_string(JerkVerdict verdict) noexcept;

/// Seven phases of constant jerk and the state at each phase start (exact integration).
struct JerkProfile {
  std::array<double, 7> t{};   ///< phase durations (s)
  std::array<double, 7> j{};   ///< phase jerks (m/s³)
  std::array<double, 8> t0{};  ///< phase start times; t0[7] = duration
  std::array<double, 8> p{}, v{}, a{};
  double duration() const noexcept { return t0[7]; }
  /// Fills t0, p, v, a from the start state and t, j.
  void integrate(const KinematicState& start) noexcept;
  /// The state at time t, clamped to [0, duration()] (j = 0 outside).
  void evaluate(double t, AxisState& out) const noexcept;
};

/// An open interval (begin, end) of durations an axis cannot realise.
struct BlockedInterval {
  double begin = 0.0;
  double end = 0.0;
};

/// One axis between arbitrary states.
class StateAxis {
 public:
  static constexpr int kMaxCandidates = 24;

  /// Step 1: the minimum-time profile and the blocked intervals. Status::Ok, or
  /// Status::InvalidInput (NaN input, bad limits, a target outside the limits, a start outside
  /// them that cannot be braked) or
  /// Status::PrimalInfeasible (unreachable); the reason is verdict().
  Status plan(const KinematicState& start, const KinematicState& target,
              const StateLimits& limits) noexcept;
  /// Step 2 (after a successful plan()): a profile of exactly `duration`. Status::Ok, or
  /// Status::InvalidInput (not planned, NaN, or the duration is infeasible: verdict()
  /// DurationBlocked) or Status::NumericalFailure (verdict() NoProfileFound).
  Status plan_duration(double duration) noexcept;

  bool valid() const noexcept { return valid_; }
  JerkVerdict verdict() const noexcept { return verdict_; }
  /// The brake and the time-optimal profile after it.
  double minimum_duration() const noexcept { return t_min_; }
  /// brake_duration() + profile().duration().
  double duration() const noexcept { return brake_.duration() + profile_.duration(); }
  int blocked_count() const noexcept { return n_blocked_; }
  const BlockedInterval& blocked(int i) const noexcept {
    return blocked_[static_cast<std::size_t>(i)];
  }
  /// True iff plan() succeeded, T ≥ minimum_duration() and T is in no blocked interval.
  bool duration_feasible(double T) const noexcept;
  /// The valid step-1 extremals found (after the brake, from brake_end()), sorted by duration
  /// (the first is the optimum).
  int candidate_count() const noexcept { return n_cand_; }
  const JerkProfile& candidate(int i) const noexcept { return cand_[static_cast<std::size_t>(i)]; }
  /// The profile after the brake: from brake_end() at time brake_duration() (its own times
  /// start at 0).
  const JerkProfile& profile() const noexcept { return profile_; }
  /// The brake pre-trajectory from start() (zero duration if the start is inside the limits):
  /// phase 0 at full jerk, phase 1 at zero jerk, the others empty.
  const JerkProfile& brake() const noexcept { return brake_; }
  double brake_duration() const noexcept { return brake_.duration(); }
  /// The state where the brake ends and profile() begins (start() without a brake).
  const KinematicState& brake_end() const noexcept { return main_start_; }
  const KinematicState& start() const noexcept { return start_; }
  const KinematicState& target() const noexcept { return target_; }
  const StateLimits& limits() const noexcept { return limits_; }

  /// The state at time t (the start state before 0, the target state after duration()).
  Status evaluate(double t, AxisState& out) const noexcept;

  /// Phase synchronisation: adopts `reference` with every jerk multiplied by `scale`,
  /// integrated from brake_end(), if it reaches this axis's target within its limits
  /// (true); otherwise leaves the profile unchanged (false).
  bool adopt_scaled(const JerkProfile& reference, double scale) noexcept;
  /// The scaled profile adopt_scaled() would adopt; true iff it passes the same check.
  bool scaled_profile(const JerkProfile& reference, double scale, JerkProfile& out) const noexcept;

 private:
  void plan_candidates() noexcept;
  void sort_candidates() noexcept;

  bool valid_ = false;
  JerkVerdict verdict_ = JerkVerdict::InvalidInput;
  KinematicState start_{}, main_start_{}, target_{};
  StateLimits limits_{};
  double t_min_ = 0.0;
  int n_cand_ = 0, n_blocked_ = 0;
  std::array<JerkProfile, kMaxCandidates> cand_{};
  std::array<BlockedInterval, 2> blocked_{};
  JerkProfile profile_{}, brake_{};
};

/// How several axes are brought to arrive together.
enum class Synchronization : std::uint8_t {
  Time,   ///< all axes last the smallest duration every axis can realise
  Phase,  ///< as Time, but if the inputs are collinear (and no axis brakes) every axis is the
          ///< limiting axis's profile scaled (a straight line); falls back to Time otherwise
  None,   ///< every axis runs its own minimum-time profile
};

/// Three axes between arbitrary states, arriving together.
class StateTrajectory {
 public:
  /// Status::Ok, or the failing axis's Status (verdict() and failed_axis() say why and where).
  Status plan(const std::array<KinematicState, 3>& start,
              const std::array<KinematicState, 3>& target, const std::array<StateLimits, 3>& limits,
              Synchronization sync = Synchronization::Time) noexcept;
  Status plan(const std::array<KinematicState, 3>& start,
              const std::array<KinematicState, 3>& target, const StateLimits& limits,
              Synchronization sync = Synchronization::Time) noexcept;

  bool valid() const noexcept { return valid_; }
  JerkVerdict verdict() const noexcept { return verdict_; }
  int failed_axis() const noexcept { return failed_axis_; }
  /// The synchronised duration (Synchronization::None: the longest axis's).
  double duration() const noexcept { return duration_; }
  /// The axis with the longest minimum duration (0, 1 or 2).
  int limiting_axis() const noexcept { return limiting_axis_; }
  /// True when the synchronised duration exceeds every minimum because of a blocked interval.
  bool skipped_blocked_interval() const noexcept { return skipped_block_; }
  /// True when Synchronization::Phase applied (the inputs were collinear).
  bool phase_synchronized() const noexcept { return phase_sync_; }
  const StateAxis& axis(int k) const noexcept { return axes_[static_cast<std::size_t>(k)]; }

  /// Position, velocity, acceleration and jerk at time t (clamped to each axis's profile).
  Status evaluate(double t, Vector3& p, Vector3& v, Vector3& a, Vector3& j) const noexcept;

 private:
  bool try_phase_sync() noexcept;

  bool valid_ = false, skipped_block_ = false, phase_sync_ = false;
  JerkVerdict verdict_ = JerkVerdict::InvalidInput;
  int failed_axis_ = -1, limiting_axis_ = 0;
  double duration_ = 0.0;
  std::array<StateAxis, 3> axes_{};
};

}  // namespace trackmpc::multicopter
