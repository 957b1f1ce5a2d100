#pragma once
// Plan files (YAML) for multicopter trajectories: a vehicle, an environment and one of
// kind primitive | waypoints | replanning with its parameters (docs/scenarios.md, "Plan
// files"). Parsing gives plain structs; run_plan() generates the trajectory with the
// multicopter layer and write_plan() writes DIR/trajectory.csv and DIR/summary.json
// (kind "plan"). Errors are ParseErrors naming file:line:column and the key. Set-up code.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "trackmpc/core/types.hpp"
#include "trackmpc/io/scenario.hpp"
#include "trackmpc/multicopter/collision.hpp"
#include "trackmpc/multicopter/replanner.hpp"
#include "trackmpc/multicopter/vehicle.hpp"

namespace trackmpc::io {

/// A full or partial multicopter state; unset optional parts are free (end states only).
struct FlatStateSpec {
  Vector3 position = Vector3::Zero();      ///< m
  Vector3 velocity = Vector3::Zero();      ///< m/s
  Vector3 acceleration = Vector3::Zero();  ///< m/s²
  bool has_position = true, has_velocity = true, has_acceleration = true;
};

struct PlanSpec {
  enum class Kind { Primitive, Waypoints, Replanning };
  std::string file, name, description;
  Kind kind = Kind::Primitive;
  multicopter::Vehicle vehicle;
  multicopter::Environment environment;
  double sample_time = 0.01;  ///< s, sampling of trajectory.csv
  double min_section = 0.02;  ///< s, Δt_min of the input-feasibility test
  // primitive
  FlatStateSpec start;    ///< primitive and replanning: initial state (all given)
  FlatStateSpec end;      ///< primitive: final state (omitted parts are free)
  double duration = 1.0;  ///< primitive: T, s; replanning: simulated time, s
  // waypoints
  Matrix points;     ///< K x 3 waypoints
  Vector durations;  ///< K-1 segment durations, s
  int order = 3;     ///< 3: minimum jerk, 4: minimum snap
  /// waypoints.time_allocation.time_weight ρ: the durations minimise energy + ρ·time
  /// (multicopter::TimeAllocator), started at `durations` (default: the chord lengths at 1 m/s,
  /// at least 0.5 s); empty: the durations as given.
  std::optional<double> time_weight;
  /// waypoints.scale_to_limits: yaw along the direction of travel (multicopter::heading_yaw) and
  /// the smallest time scaling that keeps thrust, body rates and speed within the vehicle's
  /// limits (multicopter::scale_to_limits, 100 samples per segment).
  bool scale_to_limits = false;
  // replanning
  multicopter::Goal goal;
  /// replanning.goal kind `lissajous`: the goal moves on p_i(t) = centre_i + amplitude_i
  /// sin(rate_i t + phase_i) (m, rad/s, rad), each call aiming at its position and velocity.
  struct Lissajous {
    Vector3 centre = Vector3::Zero(), amplitude = Vector3::Zero(), rate = Vector3::Zero(),
            phase = Vector3::Zero();
  };
  std::optional<Lissajous> lissajous;
  /// replanning.stop_at: from this time on (s) the goal is an emergency stop (at rest, level);
  /// empty: never.
  std::optional<double> stop_at;
  double period = 0.05;  ///< replanning interval, s
  multicopter::ReplannerSettings replanner;
  std::map<std::string, SourceLocation> locations;
};
const char* to_string(PlanSpec::Kind kind) noexcept;

PlanSpec load_plan(const std::filesystem::path& path);
PlanSpec parse_plan(const std::string& text, const std::string& file = "<string>");

/// True if the YAML text at `path` is a plan file (a plan `kind`, or without a kind the
/// sections `vehicle`, `primitive`, `waypoints` or `replanning` and no `model`), false if it looks
/// like a scenario. Throws ParseError when unreadable or not YAML.
bool is_plan_file(const std::filesystem::path& path);

/// What an input file describes: a closed-loop scenario (no `kind`), a plan or a flight.
enum class FileKind { Scenario, Plan, Flight };
/// The kind of the YAML file at `path` (the commands dispatch on it); ParseError when it cannot
/// be read, is not YAML, or its top-level `kind` is none of flight, primitive, waypoints,
/// replanning (at the kind's line).
FileKind file_kind(const std::filesystem::path& path);

/// What `trackmpc check` prints for a plan.
std::string describe(const PlanSpec& plan);

/// A generated plan, sampled every sample_time: columns t, p(3), v(3), a(3), j(3), thrust,
/// rate (the mass-normalised thrust ‖a − g‖ and the roll/pitch rate ‖j − (z·j)z‖/f).
struct PlanResult {
  Matrix samples;                  ///< rows of 15 columns as above
  bool feasible = false;           ///< every limit held (the plan is flyable)
  std::string summary_json;        ///< kind "plan": the verdicts, costs, limits (JSON object text)
  std::vector<std::string> lines;  ///< a few summary lines for the terminal
};

/// Generates the plan: one primitive (tested by the conservative input test, the speed limit
/// and the environment), a minimum-jerk/snap trajectory through waypoints (thrust and rates
/// checked on the samples), or a replanning run (a primitive replanned every `period` from the
/// state reached, executed for one period). Throws InvalidArgument for invalid settings.
PlanResult run_plan(const PlanSpec& plan);

/// DIR/trajectory.csv and DIR/summary.json; creates DIR.
void write_plan(const std::filesystem::path& dir, const PlanSpec& plan, const PlanResult& result);

}  // namespace trackmpc::io
