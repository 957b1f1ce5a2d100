#pragma once
// The receding-horizon replanning loop (Mueller, Hehn & D'Andrea 2015, Sec. V; theory.md F.0):
// every `period` the Replanner plans from the state reached, the vehicle flies the primitive it
// returns (a fresh plan or the replanner's own fallback) for one period, and the flown
// trajectory is sampled. The vehicle is assumed to follow the primitive exactly. One loop for
// every caller (the plan files of io/, the replanning demo, Python), read like ruckig's:
//
//   ReplanningLoop loop(planner, p0, v0, a0, settings);
//   while (loop.step(goal_at(loop.time())) == Status::Working) log(loop.result());
//
// Construction validates and allocates every sample row; step() is real-time safe.
#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/multicopter/replanner.hpp"

namespace trackmpc::multicopter {

struct ReplanningLoopSettings {
  double period = 0.05;      ///< s between plan() calls; each result is flown this long (> 0)
  double duration = 1.0;     ///< s of flight (> 0), rounded up to whole periods (>= 1 call)
  double sample_time = 0.0;  ///< s between recorded samples; 0 = one sample per period
};

/// Row `row` of a flat-output sample table (ReplanningLoop::kColumns columns, the layout of
/// ReplanningLoop::samples() and of trackmpc plan's trajectory.csv): t, p, v, a, j, f, rate.
/// Real-time safe.
void set_sample_row(Matrix& table, Index row, double t, const Vector3& p, const Vector3& v,
                    const Vector3& a, const Vector3& j, double f, double rate) noexcept;

class ReplanningLoop {
 public:
  /// Columns of samples(): t, p (3), v (3), a (3), j (3), thrust f = ‖a − g‖ (m/s²) and the
  /// roll/pitch rate ‖j − (z·j)z‖/f (rad/s, z = (a − g)/f; Mellinger & Kumar 2011, theory F.2).
  static constexpr Index kColumns = 15;

  /// Validates the settings and the start state (InvalidArgument naming the field), calls
  /// planner.reset() and allocates calls() × samples_per_period() + 1 sample rows. The loop
  /// keeps a reference to `planner`, which must outlive it. Allocates.
  ReplanningLoop(Replanner& planner, const Vector3& p0, const Vector3& v0, const Vector3& a0,
                 const ReplanningLoopSettings& settings = {});

  /// One period: plans towards `goal` at time(), flies result().primitive for one period
  /// (holding its end state if it ends earlier), records the period's samples at time() +
  /// i·sample_time (i < samples_per_period()) and advances the state and time(). After the
  /// last period the final state is recorded too. Returns Working when a period was flown,
  /// Ok once the run is over (then nothing is done). Real-time safe: noexcept, no allocation.
  Status step(const Goal& goal) noexcept;

  double time() const noexcept { return t_; }  ///< s, start of the next period
  const Vector3& position() const noexcept { return p_; }
  const Vector3& velocity() const noexcept { return v_; }
  const Vector3& acceleration() const noexcept { return a_; }
  /// The planner's result of the last step (its primitive is what was flown).
  const ReplannerResult& result() const noexcept { return result_; }
  Index calls() const noexcept { return calls_; }  ///< plan() calls of the whole run
  Index steps_done() const noexcept { return done_; }
  Index samples_per_period() const noexcept { return per_period_; }
  /// calls() × samples_per_period() + 1 rows; rows c·samples_per_period() ... belong to call c,
  /// the last row is the final state (with zero jerk and rate). Rows not yet flown are zero.
  const Matrix& samples() const noexcept { return samples_; }
  const ReplanningLoopSettings& settings() const noexcept { return settings_; }

  // Counts over the steps done.
  Index fresh_plans() const noexcept { return fresh_; }        ///< status Ok
  Index kept_last_feasible() const noexcept { return kept_; }  ///< fallback LastFeasible
  Index emergency_stops() const noexcept { return stops_; }    ///< fallback EmergencyStop
  Index not_flyable() const noexcept { return not_flyable_; }  ///< result().flyable false

 private:
  void record(Index row, double t, const MotionPrimitive& primitive, double tau) noexcept;

  Replanner& planner_;
  ReplanningLoopSettings settings_;
  Vector3 gravity_;
  ReplannerResult result_;
  Matrix samples_;
  Vector3 p_, v_, a_;
  double t_ = 0.0;
  Index calls_ = 0, per_period_ = 1, done_ = 0;
  Index fresh_ = 0, kept_ = 0, stops_ = 0, not_flyable_ = 0;
};

}  // namespace trackmpc::multicopter
