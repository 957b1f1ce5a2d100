#pragma once
// Scenario files (YAML) read straight into the library's own settings structs.
//
// There is one configuration model: a file fills model::LinearModel, mpc::Constraints, the
// controller's settings struct (mpc::TrackingMpcSettings, mpc::MpcForTrackingSettings or the
// target + LQR settings), estimation::DisturbanceModel and estimation::KalmanSettings. A key
// omitted from the file leaves the library's default in place (defaults live only in the
// library); what is kept beside the settings is the location of every key read, so that the
// set-up (io/run.hpp: set_up, check_scenario) can report the library's own errors at the key.
// The few things without a library counterpart are io-only and say so: the plant's
// disturbances and noise, the sets section, the solver name and T_scale; the reference is read
// into mpc::Reference, with only the CSV file name kept beside it.
// docs/scenarios.md describes every key.
//
// Reading errors are trackmpc::ParseError naming the file, line and column (1-based) and the
// key path (e.g. "controller.Q"). Unknown keys, and keys that the chosen kind does not use, are
// errors. All functions here allocate (set-up code).
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "trackmpc/core/error.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/estimation/offset_free_estimator.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/harmonic_mpc.hpp"
#include "trackmpc/mpc/mpc_for_tracking.hpp"
#include "trackmpc/mpc/periodic_mpc.hpp"
#include "trackmpc/mpc/reference.hpp"
#include "trackmpc/mpc/target.hpp"
#include "trackmpc/mpc/target_lqr.hpp"
#include "trackmpc/mpc/tracking_mpc.hpp"
#include "trackmpc/sim/plant.hpp"

namespace trackmpc::io {

/// Where a key sits in its file (1-based line and column; 0 when unknown).
struct SourceLocation {
  int line = 0;
  int column = 0;
};

/// A set-up failure (the library rejected what the file describes) reported at the key it
/// concerns: "FILE:LINE:COLUMN: controller.Q: expected a symmetric positive definite matrix".
/// A ParseError for programs that want the location; the CLI gives it exit code 4, not 3.
class SetUpError : public ParseError {
 public:
  SetUpError(const std::string& file, int line, int column, std::string key,
             const std::string& what)
      : ParseError(file, line, column, key + ": " + what), key_(std::move(key)) {}
  /// The file key, e.g. "controller.Q".
  const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

/// io-only: the continuous-time matrices when the file gave `Ac`, `Bc` (the model itself is
/// their zero-order-hold discretisation, model::LinearModel::from_continuous).
struct ContinuousModel {
  Matrix Ac, Bc;
};

enum class ControllerKind {
  Target,                  ///< steady-state target (5) with the LQR gain around it
  TrackingMpc,             ///< tracking MPC with the target's setpoint (6)
  MpcForTracking,          ///< MPC for tracking with an artificial steady state (8)
  PeriodicMpcForTracking,  ///< MPC for tracking periodic references (Limon et al. 2016)
  HarmonicMpcForTracking,  ///< harmonic MPC for tracking (Krupa et al.)
};
/// The file's names: "target", "tracking_mpc", "mpc_for_tracking", "periodic_mpc_for_tracking",
/// "harmonic_mpc_for_tracking" (the controllers' own name()).
const char* to_string(ControllerKind kind) noexcept;

/// The settings of the controller the file asks for; the alternative's index is its
/// ControllerKind.
using ControllerSettings =
    std::variant<mpc::TargetLqrSettings, mpc::TrackingMpcSettings, mpc::MpcForTrackingSettings,
                 mpc::PeriodicMpcSettings, mpc::HarmonicMpcSettings>;

/// File names of the offset costs, one per mpc::OffsetCost value: state_quadratic,
/// output_quadratic, state_one_norm, state_inf_norm.
const char* file_name(mpc::OffsetCost kind) noexcept;
/// File names of the terminal ingredients, one per mpc::TerminalKind value: invariant_set,
/// equality, none.
const char* file_name(mpc::TerminalKind kind) noexcept;
/// File names of the condensed QP's coordinates, one per mpc::QpCoordinates value: auto,
/// inputs, terminal_state.
const char* file_name(mpc::QpCoordinates kind) noexcept;

/// The QP solver names a file may give (`auto`: the library's default, the dense active set).
const std::vector<std::string>& solver_names();

/// The offset-free estimator of theory.md D: the library's disturbance model and Kalman
/// covariances, plus the io-only initial estimate.
struct EstimatorConfig {
  bool enabled = false;
  std::string disturbance_kind;              ///< "input", "output" or "custom" (as understood)
  estimation::DisturbanceModel disturbance;  ///< B_d, D_d (the file's Cd), d_max
  estimation::KalmanSettings kalman;         ///< empty matrices: the library's defaults
  Vector x0, d0;  ///< initial estimate (OffsetFreeEstimator::reset); empty: not given (0)
};

/// plant.kind: cstr, the nonlinear reactor of Pannocchia & Rawlings (sim::CstrPlant, RK4) run
/// in deviation variables around its steady state: the loop's operating point is
/// (steady.x, steady.u, steady.x), plant.x0 is a deviation from steady.x, and the unmeasured
/// inlet flow steps from F0 to (1 + inlet_flow_step)·F0 at disturbance.start.
struct CstrPlantSpec {
  sim::CstrParameters parameters;  ///< plant.parameters (the library's defaults)
  sim::CstrSteadyState steady;     ///< sim::cstr_steady_state(parameters)
  double inlet_flow_step = 0.0;    ///< plant.disturbance.inlet_flow, a fraction of F0
};

/// io-only: the simulated plant (kind linear, the default). Its own model (default: the prediction
/// model), initial state, constant disturbances switched on at `disturbance_start` and Gaussian
/// noise.
struct PlantSpec {
  std::optional<model::LinearModel> model;    ///< empty: the prediction model
  std::optional<ContinuousModel> continuous;  ///< when plant.model gave Ac, Bc
  Vector x0;                                  ///< initial state (default 0)
  Vector input_disturbance;                   ///< size nu, added to u (default 0)
  Vector state_disturbance;                   ///< size nx, added to x⁺ (default 0)
  Vector output_disturbance;                  ///< size ny, added to y (default 0)
  double disturbance_start = 0.0;             ///< s
  Vector process_noise;                       ///< size nx, standard deviations (default 0)
  Vector measurement_noise;                   ///< size ny, standard deviations (default 0)
  unsigned seed = 1;                          ///< noise generator seed
  std::optional<CstrPlantSpec> cstr;          ///< plant.kind: cstr (then model, the linear
                                              ///< disturbances and process noise are unused)
};

/// io-only: the optional `sets:` section, read by `trackmpc sets` (and by `trackmpc run`, which
/// writes the sets beside the trace when the file has the section).
struct SetsSpec {
  bool in_file = false;            ///< the file has a `sets:` section
  std::vector<Vector> references;  ///< references r for X_f(r) and X_N(r) (default: the
                                   ///< distinct values of a piecewise-constant schedule)
  std::vector<int> horizons;       ///< horizons N for X_N(r) (default: the controller's N)
};

/// io-only: the accepted range of one statistic of a run (either end may be left open).
struct ExpectedRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
};

/// io-only: the optional `expect:` section, what a run is meant to show, as ranges of the
/// statistics of io::TraceStatistics; `trackmpc run` exits 1 when one is not met. Without the
/// section (or without its failed_steps entry) no step may fail.
struct Expectations {
  ExpectedRange failed_steps{-std::numeric_limits<double>::infinity(), 0.0};
  std::optional<ExpectedRange> max_constraint_violation;
  std::optional<ExpectedRange> final_tracking_error;
};

struct Scenario {
  explicit Scenario(model::LinearModel prediction_model) : model(std::move(prediction_model)) {}

  std::string file;  ///< the path it was read from (or the name given to parse_scenario)
  std::string name;  ///< default: the file's stem
  std::string description;
  model::LinearModel model;                   ///< the prediction model (1)
  std::optional<ContinuousModel> continuous;  ///< when the file gave Ac, Bc
  /// model.kind: linearised_plant, the plant's linearisation at its steady state
  bool linearised_plant = false;
  mpc::Constraints constraints;   ///< Z of (2); an omitted bound is ±inf
  ControllerSettings controller;  ///< the controller's own settings
  /// io-only: controller.outputs, the model's outputs the controller tracks (0-based; empty:
  /// all). The controller is set up on (A, B, C and D of these rows) with these rows of D_d;
  /// the reference has one entry per controlled output.
  std::vector<Index> controlled_outputs;
  std::string solver = "auto";  ///< controller.solver.kind (one of solver_names())
  /// io-only: offset_cost.T_scale, T = T_scale·P with P the controller's terminal cost
  /// (resolved at set-up); empty: T as the file gave it or the library default.
  std::optional<double> T_scale;
  EstimatorConfig estimator;
  PlantSpec plant;
  /// r(t), read into the library's reference (piecewise for piecewise_constant and csv).
  mpc::Reference reference;
  std::string reference_file;  ///< io-only: the CSV file read (absolute path; csv only)
  double duration = 0.0;       ///< s
  SetsSpec sets;
  Expectations expect;
  /// io-only: the `variants:` section, each a complete scenario (the file with that variant's
  /// sections in place of its own) with `variant` set; empty: the file is one run.
  std::vector<Scenario> variants;
  std::string variant;              ///< this variant's name (empty: not a variant)
  std::string variant_description;  ///< this variant's description
  /// Location of every key read, by key path ("controller.N", "plant.x0", ...); "" is the
  /// top-level map.
  std::map<std::string, SourceLocation> locations;

  ControllerKind controller_kind() const noexcept {
    return static_cast<ControllerKind>(controller.index());
  }
  /// Number of outputs the controller tracks (the reference's size).
  Index controlled_size() const noexcept {
    return controlled_outputs.empty() ? model.p() : Index(controlled_outputs.size());
  }
  /// The controller's horizon N (0 for the target controller).
  Index horizon() const noexcept;
  /// The file's name of the reference kind: piecewise_constant, ramp, sine, csv or periodic.
  const char* reference_kind() const noexcept;
  /// Number of closed-loop samples: round(duration / sample_time).
  Index steps() const;
  /// Location of a key path, or of the closest parent that has one (the top-level map, else
  /// {0,0}).
  SourceLocation locate(const std::string& key_path) const;
  /// True if the key itself was read from the file (not only a parent).
  bool has_key(const std::string& key_path) const { return locations.count(key_path) > 0; }
};

/// Reads and validates a scenario file. Throws ParseError (file:line:column: key: message),
/// also when the file cannot be opened. Nothing is set up (see check_scenario in io/run.hpp).
Scenario load_scenario(const std::filesystem::path& path);

/// Parses scenario text; `file` names it in error messages and anchors relative paths (CSV
/// references) at its directory.
Scenario parse_scenario(const std::string& text, const std::string& file = "<string>");

/// A few human-readable lines saying what the scenario would build (dimensions, model, constraints,
/// controller, horizon, solver, estimator, plant, reference, duration): `trackmpc check`.
std::string describe(const Scenario& scenario);

/// A ParseError located at `key_path` of `scenario` with message "key_path: what".
[[noreturn]] void throw_at(const Scenario& scenario, const std::string& key_path,
                           const std::string& what);

}  // namespace trackmpc::io
