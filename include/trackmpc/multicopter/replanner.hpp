#pragma once
// Rapid replanning with motion primitives (Mueller, Hehn & D'Andrea 2015, Sec. V; theory.md
// F.0/F.1): from the current full state, generate a grid of candidate primitives (durations ×
// end states) towards a goal, rank them by cost and return the cheapest one that passes the
// input test, the speed limit and every position constraint. When none passes, the replanner
// owns the fallback (ReplanFallback): it continues the last feasible primitive or makes an
// emergency stop, as mpc::TrackingMpc owns its own. All storage is allocated at construction;
// plan() is real-time safe.
#include <cstdint>
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/multicopter/collision.hpp"
#include "trackmpc/multicopter/feasibility.hpp"
#include "trackmpc/multicopter/motion_primitive.hpp"
#include "trackmpc/multicopter/vehicle.hpp"

namespace trackmpc::multicopter {

/// Where to go.
struct Goal {
  enum class Kind : std::uint8_t {
    Point,   ///< final position fixed; velocity/acceleration fixed if the flags say so
    Region,  ///< final position anywhere in `region` (sampled on a grid), v/a as for Point
    Stop,    ///< emergency stop: final velocity zero, position free (acceleration zero or free)
  };
  Kind kind = Kind::Point;
  Vector3 position = Vector3::Zero();      ///< m (Point)
  Vector3 velocity = Vector3::Zero();      ///< m/s (Point, Region; used if fix_velocity)
  Vector3 acceleration = Vector3::Zero();  ///< m/s² (Point, Region; used if fix_acceleration)
  bool fix_velocity = true;                ///< Point/Region: fix the final velocity
  bool fix_acceleration = true;            ///< Point/Region/Stop: fix the final acceleration
  Box region;                              ///< Region only
  /// Point only: the goal moves at constant `velocity`; a candidate of duration T aims at
  /// position + velocity·T (intercepting a moving target).
  bool moving = false;

  /// Arrive at p with velocity v (default: at rest) and zero acceleration.
  static Goal point(const Vector3& p, const Vector3& v = Vector3::Zero());
  /// Arrive at p with full final state (p, v, a).
  static Goal point(const Vector3& p, const Vector3& v, const Vector3& a);
  /// Intercept a target now at p moving at constant velocity v: arrive at p + v·T with
  /// velocity v; acceleration free.
  static Goal moving_point(const Vector3& p, const Vector3& v);
  /// Reach p with free final velocity and acceleration (a fly-through).
  static Goal point_only(const Vector3& p);
  /// End anywhere inside `box`, at rest (v = 0, a = 0).
  static Goal region_at_rest(const Box& box);
  /// Stop: v = 0 and, if zero_acceleration, a = 0; position free.
  static Goal stop(bool zero_acceleration = true);
};

/// What plan() flies when no candidate towards the goal is feasible (ReplannerSettings).
enum class ReplanFallback : std::uint8_t {
  /// Continue the last feasible primitive from where the vehicle is along it; once it is
  /// exhausted (or there is none) make an emergency stop. The default.
  KeepLastFeasible,
  /// Make an emergency stop from the current state at once (a stop already under way is
  /// continued).
  EmergencyStop,
};
const char* to_string(ReplanFallback fallback) noexcept;

/// What ReplannerResult::primitive is (which fallback plan() used).
enum class ReplanFallbackUsed : std::uint8_t {
  None,           ///< a fresh plan: the cheapest feasible candidate towards the goal
  LastFeasible,   ///< the rest of the last feasible plan, from plan_age s into it
  EmergencyStop,  ///< a stop: Goal::stop from the current state, or the rest of one under way
};
const char* to_string(ReplanFallbackUsed fallback) noexcept;

struct ReplannerSettings {
  double min_duration = 0.5;     ///< shortest candidate duration, s
  double max_duration = 3.0;     ///< longest candidate duration, s
  int num_durations = 11;        ///< durations linearly spaced in [min, max]
  int region_samples = 3;        ///< end positions per axis inside a Region goal (grid, >= 1)
  double duration_weight = 0.0;  ///< rank by J + duration_weight·T (J in m²/s⁶, T in s)
  double min_section = 0.02;     ///< Δt_min of the input test, s
  bool test_all = false;         ///< test every candidate (full statistics) instead of stopping
                                 ///< at the cheapest feasible one; the result is the same
  ReplanFallback fallback = ReplanFallback::KeepLastFeasible;  ///< when nothing is feasible
};

struct ReplannerResult {
  /// Ok: `primitive` is a fresh plan, the cheapest feasible candidate towards the goal.
  /// PrimalInfeasible: no candidate passed; `primitive` is the fallback named by `fallback`.
  /// InvalidInput: NaN/Inf state or time, or a malformed goal; `primitive` is the fallback (the
  /// last feasible plan can be continued without a state; a stop needs a finite one).
  /// Whatever the status, `primitive` is what to fly from now on (t = 0 is this call's
  /// t_now); `flyable` says whether it passed every test.
  Status status = Status::NotSetUp;
  ReplanFallbackUsed fallback = ReplanFallbackUsed::None;
  /// False only when even the emergency stop failed the tests (or could not be generated):
  /// `primitive` is then the cheapest stop candidate, or invalid if the state was not finite.
  bool flyable = false;
  MotionPrimitive primitive;
  /// Seconds since `primitive` was planned: 0 for a fresh plan or a new stop, the time into the
  /// kept plan for a continued one (its tail from plan_age on is `primitive`).
  double plan_age = 0.0;
  double cost = 0.0;  ///< ranking cost J + duration_weight·T of `primitive`
  int candidates_generated = 0;
  int candidates_tested = 0;
  int candidates_feasible = 0;  ///< among those tested towards the goal
  // Rejections among the tested candidates towards the goal, by the first test failed.
  int rejected_thrust_high = 0;
  int rejected_thrust_low = 0;
  int rejected_rates = 0;
  int rejected_indeterminable = 0;
  int rejected_velocity = 0;
  int rejected_position = 0;   ///< half-spaces, arena or obstacles
  double solve_time_us = 0.0;  ///< wall time of plan(), µs (the fallback included)
};

class Replanner {
 public:
  /// Validates vehicle, environment and settings (throws InvalidArgument naming the field)
  /// and allocates the candidate storage.
  Replanner(const Vehicle& vehicle, const Environment& environment,
            const ReplannerSettings& settings = {});

  /// Plans from (p0, v0, a0) at time t_now (s, any clock that does not run backwards between
  /// calls) towards `goal`. The replanner remembers the last flyable primitive it returned and
  /// the t_now it was planned at: when no candidate is feasible, the fallback continues it at
  /// τ = t_now − (its t_now), i.e. from where a vehicle that flew it is now (its own state at τ,
  /// not (p0, v0, a0)), until τ reaches its duration; then, or if the clock went backwards,
  /// an emergency stop is planned from (p0, v0, a0) over the same durations and remembered in
  /// turn, so a stop is flown to rest. Real-time safe: noexcept, no allocation.
  Status plan(const Vector3& p0, const Vector3& v0, const Vector3& a0, const Goal& goal,
              double t_now, ReplannerResult& result) noexcept;

  /// Forgets the remembered primitive (the next fallback is an emergency stop). Real-time safe.
  void reset() noexcept { kept_valid_ = false; }
  /// Whether a primitive is remembered, which, and the t_now it was planned at.
  bool has_kept() const noexcept { return kept_valid_; }
  const MotionPrimitive& kept() const noexcept { return kept_; }
  double kept_since() const noexcept { return kept_since_; }

  /// The largest number of candidates one plan() call generates (Region goals).
  int max_candidates() const noexcept { return static_cast<int>(candidates_.size()); }
  /// The candidate durations, s.
  const std::vector<double>& durations() const noexcept { return durations_; }
  const FeasibilityChecker& checker() const noexcept { return checker_; }
  const Environment& environment() const noexcept { return environment_; }
  const ReplannerSettings& settings() const noexcept { return settings_; }
  /// Replaces the environment (set-up: validates and allocates).
  void set_environment(const Environment& environment);

 private:
  FeasibilityChecker checker_;
  Environment environment_;
  ReplannerSettings settings_;
  std::vector<double> durations_;
  std::vector<MotionPrimitive> candidates_;
  std::vector<double> costs_;
  std::vector<int> order_;
  MotionPrimitive kept_;  ///< last flyable primitive returned (fresh plan or emergency stop)
  double kept_since_ = 0.0;
  bool kept_valid_ = false;
  bool kept_is_stop_ = false;      ///< kept_ ends at rest with a free position (a stop)
  bool kept_by_fallback_ = false;  ///< kept_ is an emergency stop planned by the fallback

  // Generates and tests the candidates towards `goal` from (p0, v0, a0); the index of the
  // cheapest feasible one, or -1 (then `cheapest` is the cheapest candidate, or -1 if none
  // could be generated). Counts go to `result` when `count` is set.
  int search(const Vector3& p0, const Vector3& v0, const Vector3& a0, const Goal& goal,
             ReplannerResult& result, bool count, int& cheapest) noexcept;
  // The fallback when no fresh plan was found; sets everything but status and timing.
  void fall_back(const Vector3& p0, const Vector3& v0, const Vector3& a0, bool state_ok,
                 double t_now, ReplannerResult& result) noexcept;
  void keep(const MotionPrimitive& primitive, double t_now, bool is_stop,
            bool by_fallback) noexcept;
};

}  // namespace trackmpc::multicopter
