#pragma once
// Running what a scenario describes: build the controller (and estimator) of mpc/ from the
// parsed io::Scenario, simulate the closed loop with sim::ClosedLoop and write the results;
// compute the controller's sets for `trackmpc sets`. All of this is set-up code (allocates,
// throws); the simulated loop itself calls only the real-time functions of the controller.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "trackmpc/estimation/offset_free_estimator.hpp"
#include "trackmpc/io/scenario.hpp"
#include "trackmpc/io/write.hpp"
#include "trackmpc/mpc/controller.hpp"
#include "trackmpc/sim/closed_loop.hpp"
#include "trackmpc/sim/plant.hpp"
#include "trackmpc/sim/trace.hpp"

namespace trackmpc::io {

/// What a scenario sets up: the controller (through the mpc::Controller interface), the
/// estimator (null without one), the plant and the closed loop over them (built, not run).
/// All owned here; the loop refers to the others, which stay where they are when a SetUp moves.
struct SetUp {
  std::unique_ptr<mpc::Controller> controller;
  std::unique_ptr<estimation::OffsetFreeEstimator> estimator;
  std::unique_ptr<sim::Plant> plant;  ///< sim::LtiPlant, or sim::CstrPlant (plant.kind: cstr)
  std::unique_ptr<sim::ClosedLoop> loop;
  /// Set-up facts of the controller as a JSON object text (kind, K, P, n_θ, QP size, ...).
  std::string controller_json;
};

/// The one place that turns a scenario into controller + estimator + plant + reference, shared
/// by check_scenario, run_scenario and compute_sets_json. Each part is built by the library
/// from the scenario's settings (nothing is simulated). Throws SetUpError at the file key the
/// library's complaint concerns: its InvalidArgument names arguments like "settings.Q", which is
/// reported at controller.Q; a key not in the file at its closest parent.
SetUp set_up(const Scenario& scenario);

/// The whole set-up `run` would do, without simulating (`trackmpc check`): everything
/// run_scenario rejects is rejected here, with file, line and column; the scenario's own set-up,
/// then every variant's (a variant's SetUpError names it).
void check_scenario(const Scenario& scenario);

/// The limit cycle of a periodic or harmonic MPC run (mpc::PeriodicMpcForTracking,
/// mpc::HarmonicMpcForTracking), over the run's last period T (k = K−T..K−1) of the controlled
/// outputs; y_r is the artificial trajectory's output at the sample (the trace's r_a).
struct PeriodicStatistics {
  Index period = 0;          ///< T (samples)
  double offset_cost = 0.0;  ///< V_p (V_h) of the last solve
  double max_abs_y_minus_y_r = 0.0;
  double max_abs_y_minus_r = 0.0;
  double max_abs_x_k_plus_T_minus_x_k = 0.0;  ///< 0 when the run is shorter than 2T
  Matrix y_r_last;                            ///< the last solve's y_r(0..T−1) (p x T)
  Index qp_variables = 0, qp_constraints = 0;
};

struct RunResult {
  sim::Trace trace;
  TraceStatistics statistics;
  /// Set-up facts of the controller as a JSON object text (kind, K, P, n_θ, QP size, ...).
  std::string controller_json;
  /// The scenario with the controller's settings as the library resolved them (empty weights
  /// filled in); written as summary.json's "scenario".
  std::optional<Scenario> resolved;
  /// Set for the periodic and harmonic MPC.
  std::optional<PeriodicStatistics> periodic;
  /// The scenario's `expect:` ranges this run misses (unmet_expectations); empty: all met.
  std::vector<std::string> unmet;
};

/// One sentence per statistic outside its `expect:` range, e.g. "failed_steps = 3, expected at
/// most 0"; empty when every expectation is met.
std::vector<std::string> unmet_expectations(const Expectations& expect,
                                            const TraceStatistics& statistics);

/// set_up() (throwing its SetUpError), then simulates scenario.steps() samples with
/// sim::ClosedLoop.
RunResult run_scenario(const Scenario& scenario, const sim::ProgressFn& progress = {});

/// Writes DIR/trace.csv and DIR/summary.json (kind "closed_loop"), replacing DIR as a whole
/// (io::write_directory_atomic: nothing of an earlier run stays in DIR).
void write_run(const std::filesystem::path& dir, const Scenario& scenario, const RunResult& run);
/// The same two files into the existing folder DIR, beside what is there (the building block of
/// write_run and of a comparison's DIR/<variant>/).
void write_run_files(const std::filesystem::path& dir, const Scenario& scenario,
                     const RunResult& run);

/// The sets of the scenario's controller in the (x1, x2) plane, as a JSON object text with
/// kind "sets": for tracking_mpc the terminal sets X_f(r) and feasible sets X_N(r) for every
/// sets.references / sets.horizons; for mpc_for_tracking also X_N^t, Proj_x Γ and Proj_x Z_s.
/// Each set is {name, label, vertices (list of [x1, x2], counter-clockwise)}; "facts" lists
/// memberships of x0. Sets up the scenario as check_scenario() does first; throws SetUpError at
/// the key when nx < 2 or the controller is a target.
std::string compute_sets_json(const Scenario& scenario);

/// Writes the text of compute_sets_json() as DIR/sets.json and DIR/summary.json; creates DIR.
void write_sets_json(const std::filesystem::path& dir, const std::string& sets_json);

/// One line per set of compute_sets_json() text: name, vertices, whether x0 is inside.
std::string sets_summary_lines(const std::string& sets_json);

/// Everything `trackmpc run` does with a closed-loop scenario file: its sets when the file has a
/// `sets:` section, then its closed loop, or one closed loop per variant.
struct ScenarioRuns {
  std::vector<RunResult> runs;  ///< one per variant (file order), or the scenario's one run
  std::string sets_json;        ///< compute_sets_json(); empty without a `sets:` section
  /// True when every run meets its expectations (by default: no failed step).
  bool ok() const;
};

/// Runs what the file describes (see ScenarioRuns); `progress` is told about each run in turn.
/// Throws SetUpError (at the key, naming the variant) like run_scenario.
ScenarioRuns run_scenario_file(const Scenario& scenario, const sim::ProgressFn& progress = {});

/// Writes what run_scenario_file computed into DIR (created):
///   one run:  DIR/trace.csv, DIR/summary.json (kind "closed_loop") and DIR/sets.json;
///   variants: DIR/summary.json (kind "comparison": the runs, their statistics and folders),
///             DIR/sets.json and DIR/<variant>/{trace.csv,summary.json} (kind "closed_loop").
/// sets.json only with a `sets:` section. Throws trackmpc::Error when a file cannot be written.
void write_scenario_runs(const std::filesystem::path& dir, const Scenario& scenario,
                         const ScenarioRuns& runs);

/// What `trackmpc run` prints about them: one line per run (steps, failures, violation,
/// tracking error, solve times, unmet expectations) and one per set.
std::string scenario_runs_lines(const Scenario& scenario, const ScenarioRuns& runs);

}  // namespace trackmpc::io
