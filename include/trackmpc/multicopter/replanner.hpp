#pragma once
// Rapid replanning with motion primitives (Mueller, Hehn & D'Andrea 2015, Sec. V; theory.md
// F.0/F.1): from the current full state, generate a grid of candidate primitives (durations ×
// end states) towards a goal, rank them by cost and return the cheapest one that passes the
// input test, the speed limit and every position constraint. All storage is allocated at
// construction; plan() is real-time safe.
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

struct ReplannerSettings {
  double min_duration = 0.5;     ///< shortest candidate duration, s
  double max_duration = 3.0;     ///< longest candidate duration, s
  int num_durations = 11;        ///< durations linearly spaced in [min, max]
  int region_samples = 3;        ///< end positions per axis inside a Region goal (grid, >= 1)
  double duration_weight = 0.0;  ///< rank by J + duration_weight·T (J in m²/s⁶, T in s)
  double min_section = 0.02;     ///< Δt_min of the input test, s
  bool test_all = false;         ///< test every candidate (full statistics) instead of stopping
                                 ///< at the cheapest feasible one; the result is the same
};

struct ReplannerResult {
  /// Ok: `primitive` is the cheapest feasible candidate. PrimalInfeasible: no candidate passed
  /// (primitive holds the cheapest candidate regardless, marked by status, for a fallback).
  /// InvalidInput: NaN/Inf state or a malformed goal.
  Status status = Status::NotSetUp;
  MotionPrimitive primitive;
  double cost = 0.0;  ///< ranking cost J + duration_weight·T of `primitive`
  int candidates_generated = 0;
  int candidates_tested = 0;
  int candidates_feasible = 0;  ///< among those tested
  // Rejections among the tested candidates, by the first test failed.
  int rejected_thrust_high = 0;
  int rejected_thrust_low = 0;
  int rejected_rates = 0;
  int rejected_indeterminable = 0;
  int rejected_velocity = 0;
  int rejected_position = 0;   ///< half-spaces, arena or obstacles
  double solve_time_us = 0.0;  ///< wall time of plan(), µs
};

class Replanner {
 public:
  /// Validates vehicle, environment and settings (throws InvalidArgument naming the field)
  /// and allocates the candidate storage.
  Replanner(const Vehicle& vehicle, const Environment& environment,
            const ReplannerSettings& settings = {});

  /// Plans from (p0, v0, a0) towards `goal`. Real-time safe: noexcept, no allocation.
  Status plan(const Vector3& p0, const Vector3& v0, const Vector3& a0, const Goal& goal,
              ReplannerResult& result) noexcept;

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
};

}  // namespace trackmpc::multicopter
