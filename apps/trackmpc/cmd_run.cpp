// trackmpc run SCENARIO.yaml [--out DIR] and trackmpc sets SCENARIO.yaml [--out DIR].
#include <iostream>
#include <ostream>

#include "cmd_common.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io.hpp"

namespace trackmpc::apps {
namespace {

std::filesystem::path out_dir(const std::string& out, const std::string& name) {
  return out.empty() ? std::filesystem::path("out") / name : std::filesystem::path(out);
}

int write_failed(const Error& e) {
  std::cerr << "trackmpc run: error: " << e.what() << "\n";
  return static_cast<int>(kExitWriteFailed);
}

// A flight scenario (kind: flight): flown (one flight per variant), DIR/{trace.csv,summary.json}
// (kind "flight") or DIR/summary.json (kind "flight_comparison") and DIR/<variant>/.
int run_flight_file(const std::string& file, const std::string& out, std::ostream& print) {
  const io::FlightScenario s = io::load_flight_scenario(file);
  ProgressBar bar("run " + s.name, stderr_is_terminal());
  bar.status("setting up the flight stack and flying");
  const io::FlightRuns r = io::run_flight_file(s);
  bar.finish();
  const std::filesystem::path dir = out_dir(out, s.name);
  try {
    io::write_flight_runs(dir, s, r);
  } catch (const Error& e) {
    return write_failed(e);
  }
  print << io::flight_runs_lines(s, r) << "wrote " << dir.string()
        << (s.variants.empty() ? "/{trace.csv,summary.json}" : "/{summary.json,<variant>/}")
        << "\n";
  return static_cast<int>(r.ok() ? kExitOk : kExitFailed);
}

// A plan file (trackmpc plan): DIR/{trajectory.csv,summary.json} (kind "plan").
int run_plan_file(const std::string& file, const std::string& out, std::ostream& print) {
  const io::PlanSpec plan = io::load_plan(file);
  ProgressBar bar("plan " + plan.name, stderr_is_terminal());
  bar.status("planning");
  const io::PlanResult result = io::run_plan(plan);
  bar.finish();
  const std::filesystem::path dir = out_dir(out, plan.name);
  try {
    io::write_plan(dir, plan, result);
  } catch (const Error& e) {
    return write_failed(e);
  }
  for (const auto& l : result.lines) print << l << "\n";
  print << (result.feasible ? "feasible" : "NOT feasible") << ": wrote " << dir.string()
        << "/{trajectory.csv,summary.json}\n";
  return static_cast<int>(result.feasible ? kExitOk : kExitFailed);
}

// A closed-loop scenario: its sets (sets: section), its run or one per variant.
int run_scenario_file(const std::string& file, const std::string& out, bool progress,
                      std::ostream& print) {
  const io::Scenario s = io::load_scenario(file);
  ProgressBar bar("run " + s.name, progress && stderr_is_terminal());
  // The set-up (controller, terminal and invariant sets, a sets: section) can take seconds.
  bar.status("setting up (controller, invariant sets)");
  const io::ScenarioRuns r =
      io::run_scenario_file(s, [&](Index done, Index total) { bar.update(done, total); });
  bar.finish();
  const std::filesystem::path dir = out_dir(out, s.name);
  try {
    io::write_scenario_runs(dir, s, r);
  } catch (const Error& e) {
    return write_failed(e);
  }
  print << io::scenario_runs_lines(s, r) << "wrote " << dir.string()
        << (s.variants.empty() ? "/{trace.csv,summary.json}" : "/{summary.json,<variant>/}")
        << (r.sets_json.empty() ? "" : " and sets.json") << "\n";
  return static_cast<int>(r.ok() ? kExitOk : kExitFailed);
}

}  // namespace

int run_file(const std::string& file, const std::string& out, bool progress, std::ostream& print) {
  switch (io::file_kind(file)) {
    case io::FileKind::Flight: return run_flight_file(file, out, print);
    case io::FileKind::Plan: return run_plan_file(file, out, print);
    case io::FileKind::Scenario: break;
  }
  return run_scenario_file(file, out, progress, print);
}

void add_run_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "Run what a scenario, flight or plan file describes");
  auto file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("FILE", *file, "scenario, flight or plan file (YAML)")->required();
  cmd->add_option("--out", *out, "output directory (default: out/<name>)");
  cmd->add_flag("--no-progress", *quiet, "no progress bar (it is drawn only on a terminal)");
  cmd->footer(
      "Example:\n  trackmpc run examples/fig2_mpc_for_tracking.yaml --out out/fig2\n"
      "A closed-loop scenario writes DIR/trace.csv (one row per sample) and DIR/summary.json\n"
      "(kind \"closed_loop\"), and DIR/sets.json when it has a `sets:` section; with `variants:`\n"
      "DIR/summary.json (kind \"comparison\") and one DIR/<variant>/ per run. A flight file\n"
      "(`kind: flight`) writes kind \"flight\", a plan file what `trackmpc plan` writes. Exit\n"
      "code 1 when a run misses its `expect:` ranges (default: a step did not solve; the\n"
      "results are still written) or a plan is infeasible, 3 for a bad file, 4 when the set-up\n"
      "fails.");
  cmd->callback([file, out, quiet] {
    throw CLI::RuntimeError(
        guarded("run", [&] { return run_file(*file, *out, !*quiet, std::cout); }));
  });
}

void add_sets_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "sets", "Compute the sets of a scenario's controller (X_f(r), X_N(r), X_N^t, Proj_x Gamma)");
  auto file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("SCENARIO", *file, "scenario file (YAML)")->required();
  cmd->add_option("--out", *out, "output directory (default: out/<scenario name>_sets)");
  cmd->footer(
      "Example:\n  trackmpc sets examples/fig1_tracking_mpc.yaml --out out/fig1_sets\n"
      "Writes DIR/sets.json and DIR/summary.json (kind \"sets\"): every set as a vertex list in\n"
      "the (x1, x2) plane, for the references and horizons of the scenario's `sets:` section,\n"
      "and whether x0 lies in each feasible set. Exit code 4 when a set cannot be computed.");
  cmd->callback([file, out] {
    throw CLI::RuntimeError(guarded("sets", [&] {
      expect_file_kind(*file, io::FileKind::Scenario, "sets");
      const io::Scenario s = io::load_scenario(*file);
      const std::filesystem::path dir = out->empty()
                                            ? std::filesystem::path("out") / (s.name + "_sets")
                                            : std::filesystem::path(*out);
      ProgressBar bar("sets " + s.name, stderr_is_terminal());
      bar.status("computing the sets");
      const std::string text = io::compute_sets_json(s);
      bar.finish();
      try {
        io::write_sets_json(dir, text);
      } catch (const Error& e) {
        std::cerr << "trackmpc sets: error: " << e.what() << "\n";
        return static_cast<int>(kExitWriteFailed);
      }
      std::cout << io::sets_summary_lines(text) << "wrote " << dir.string()
                << "/{sets.json,summary.json}\n";
      return static_cast<int>(kExitOk);
    }));
  });
}

}  // namespace trackmpc::apps
