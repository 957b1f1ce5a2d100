#pragma once
// The references a multicopter's outer loop tracks (docs/flight.md): a plan's flat outputs
// r = (p, v, a) ∈ R⁹ per sample (the outer model's outputs, multicopter/outer_loop.hpp), from
//   - a plan made before the flight (minimum snap through waypoints, a jerk-limited move
//     between rest or arbitrary states, a motion primitive, any function of time): sampled once
//     into an mpc::Reference (sampled kind). The outer model's outputs are its whole state, so
//     r is the state reference x_ref that a previewing MPC feeds forward over its horizon
//     (the MPCs take no input reference u_ref);
//   - a planner that replans while flying (motion primitives towards a moving goal at the
//     outer-loop rate): a sim::ReferenceSource that sim::ClosedLoop asks every sample.
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "trackmpc/core/types.hpp"
#include "trackmpc/mpc/reference.hpp"
#include "trackmpc/multicopter/jerk_limited.hpp"
#include "trackmpc/multicopter/jerk_limited_state.hpp"
#include "trackmpc/multicopter/motion_primitive.hpp"
#include "trackmpc/multicopter/piecewise_polynomial.hpp"
#include "trackmpc/multicopter/replanner.hpp"
#include "trackmpc/sim/closed_loop.hpp"

namespace trackmpc::sim {

/// r(t) = (p, v, a)(t) of a position polynomial, sampled every dt over [0, duration] (the last
/// state held afterwards). Set-up: allocates; throws InvalidArgument for an empty trajectory,
/// dt <= 0 or a non-finite sample (naming "trajectory").
mpc::Reference flat_reference(const multicopter::PiecewisePolynomial& position, double dt,
                              double duration = -1.0 /* the trajectory's own */);
/// The same for a jerk-limited point-to-point move.
mpc::Reference flat_reference(const multicopter::JerkLimitedTrajectory& move, double dt);

/// A jerk-limited motion between arbitrary states (its brakes included), sampled every dt over
/// [0, duration]; after its end the reference holds the target state (its velocity and
/// acceleration too: the last sample). Set-up: allocates; throws InvalidArgument naming
/// "trajectory" for an unplanned motion, or "dt".
mpc::Reference flat_reference(const multicopter::StateTrajectory& move, double dt);
/// The same for a motion primitive over [0, T] (then its end state held).
mpc::Reference flat_reference(const multicopter::MotionPrimitive& primitive, double dt);
/// A goal that moves: at time t it is at position(t) with velocity velocity(t) (a circle, a
/// straight line, ...). Evaluated by the replanner every period (no allocation in the callback
/// is the caller's duty for a real-time loop).
struct MovingGoal {
  std::function<Vector3(double)> position;
  std::function<Vector3(double)> velocity;
  /// A goal on a horizontal circle: centre, radius (m), angular rate (rad/s), phase (rad).
  static MovingGoal circle(const Vector3& centre, double radius, double rate, double phase = 0.0);
  /// A goal moving on a line p0 + v t.
  static MovingGoal line(const Vector3& p0, const Vector3& v);
  /// A goal that jumps every `period` s to a new point drawn uniformly from the box
  /// centre ± half_size (seeded std::mt19937_64; the points are drawn here, for `jumps` periods,
  /// the last one held), at rest: a planner's worst case of sudden new targets.
  static MovingGoal random_jumps(const Vector3& centre, const Vector3& half_size, double period,
                                 int jumps, std::uint64_t seed);
};

struct ReplanningReferenceSettings {
  double period = 0.02;  ///< s between replans (one per outer sample at 50 Hz)
  /// Replan from the controller's state estimate (p̂, v̂, a) (Mueller et al. 2015 replan from
  /// the measured state) or from the current plan's own state at t (plan continuity).
  bool from_estimate = false;
  /// Aim at the goal's predicted position (intercept, Goal::moving_point) or at where it is now.
  bool intercept = true;
};

/// Motion-primitive replanning towards a moving goal as a ClosedLoop reference source: every
/// `period` s it plans a primitive (multicopter::Replanner, with its fallback) and serves the
/// window r(t + j T_s) = (p, v, a) of the current primitive (its end state held after its end).
/// window() is real-time safe when the goal's callbacks are.
class ReplanningReference final : public ReferenceSource {
 public:
  /// The replanner is used (and must outlive this object). x0: the start state (p, v, a).
  ReplanningReference(multicopter::Replanner& replanner, MovingGoal goal, const Vector3& p0,
                      const ReplanningReferenceSettings& settings = {});
  Index size() const noexcept override { return 9; }
  Status window(double t, double dt, const VectorCRef& x, MatrixRef window) noexcept override;
  void reset() noexcept override;

  Index replans() const noexcept { return replans_; }      ///< plans made so far
  Index fallbacks() const noexcept { return fallbacks_; }  ///< of which the replanner's fallback
  Index unflyable() const noexcept { return unflyable_; }  ///< plans that failed every test
  const multicopter::ReplannerResult& last() const noexcept { return result_; }

 private:
  Status replan(double t, const VectorCRef& x) noexcept;
  multicopter::Replanner* replanner_;
  MovingGoal goal_;
  Vector3 p0_;
  ReplanningReferenceSettings settings_;
  multicopter::ReplannerResult result_;
  multicopter::MotionPrimitive plan_;
  double plan_start_ = 0.0, next_replan_ = 0.0;
  bool have_plan_ = false;
  Index replans_ = 0, fallbacks_ = 0, unflyable_ = 0;
};

}  // namespace trackmpc::sim
