#pragma once
// Running what a scenario describes: build the controller (and estimator) of mpc/ from the
// parsed io::Scenario, simulate the closed loop with sim::ClosedLoop and write the results;
// compute the controller's sets for `trackmpc sets`. All of this is set-up code (allocates,
// throws); the simulated loop itself calls only the real-time functions of the controller.
#include <filesystem>
#include <string>

#include "trackmpc/io/scenario.hpp"
#include "trackmpc/io/write.hpp"
#include "trackmpc/sim/closed_loop.hpp"
#include "trackmpc/sim/trace.hpp"

namespace trackmpc::io {

struct RunResult {
  sim::Trace trace;
  TraceStatistics statistics;
  /// Set-up facts of the controller as a JSON object text (kind, K, P, n_θ, QP size, ...).
  std::string controller_json;
};

/// Builds the controller (+ estimator) and the plant, then simulates scenario.steps() samples.
/// Throws what the controller's set-up throws (InvalidArgument, NumericalError, ...), with the
/// scenario file and the controller key's line in the message.
RunResult run_scenario(const Scenario& scenario, const sim::ProgressFn& progress = {});

/// Writes DIR/trace.csv and DIR/summary.json (kind "closed_loop"); creates DIR.
void write_run(const std::filesystem::path& dir, const Scenario& scenario, const RunResult& run);

/// The sets of the scenario's controller in the (x1, x2) plane, as a JSON object text with
/// kind "sets": for tracking_mpc the terminal sets X_f(r) and feasible sets X_N(r) for every
/// sets.references / sets.horizons; for mpc_for_tracking also X_N^t, Proj_x Γ and Proj_x Z_s.
/// Each set is {name, label, vertices (list of [x1, x2], counter-clockwise)}; "facts" lists
/// memberships of x0. Throws InvalidArgument when nx < 2 or the controller is a target.
std::string compute_sets_json(const Scenario& scenario);

/// Writes the text of compute_sets_json() as DIR/sets.json and DIR/summary.json; creates DIR.
void write_sets_json(const std::filesystem::path& dir, const std::string& sets_json);

/// One line per set of compute_sets_json() text: name, vertices, whether x0 is inside.
std::string sets_summary_lines(const std::string& sets_json);

}  // namespace trackmpc::io
