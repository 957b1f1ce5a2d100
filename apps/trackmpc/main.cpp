// The trackmpc command-line tool: a thin client of the public API.
#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "cmd_common.hpp"
#include "demos.hpp"
#include "trackmpc/trackmpc.hpp"

namespace trackmpc::apps {
void add_campaign_command(CLI::App& app);  // cmd_campaign.cpp

namespace {
// The command named by argv[1], checked before CLI11 parses: CLI11 answers an unknown command
// with "A subcommand is required" (and `trackmpc UNKNOWN --help` with the main help, exit 0).
// Returns the exit code of a bad command line, or -1 when argv[1] is a command or an option.
int check_command_name(CLI::App& app, int argc, char** argv) {
  std::string names;
  bool known = false;
  for (const CLI::App* sub : app.get_subcommands({})) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
    if (argc > 1 && sub->get_name() == argv[1]) known = true;
  }
  if (argc > 1 && (known || argv[1][0] == '-')) return -1;
  if (argc <= 1) {
    std::cerr << "trackmpc: error: expected a command, one of: " << names << " (trackmpc --help)\n";
  } else {
    std::cerr << "trackmpc: error: unknown command '" << argv[1] << "' (expected one of: " << names
              << "; trackmpc --help)\n";
  }
  return kExitUsage;
}
}  // namespace
}  // namespace trackmpc::apps

int main(int argc, char** argv) {
  using namespace trackmpc::apps;
  CLI::App app{"trackmpc: tracking MPC and multicopter trajectory generation"};
  app.set_version_flag("--version", std::string(trackmpc::version()));
  app.require_subcommand(1);
  app.footer(
      "Examples:\n"
      "  trackmpc check examples/fig2_mpc_for_tracking.yaml\n"
      "  trackmpc run examples/fig2_mpc_for_tracking.yaml --out out/fig2\n"
      "  trackmpc sets examples/fig1_tracking_mpc.yaml --out out/fig1_sets\n"
      "  trackmpc plan examples/plan_waypoints.yaml --out out/plan_waypoints\n"
      "  trackmpc campaign examples/campaigns/theorem1.yaml --out out/theorem1\n"
      "  trackmpc demo --out out\n"
      "Exit codes:\n"
      "  0 ok\n"
      "  1 ran, but failed (a step did not solve, a plan is infeasible, a demo failed)\n"
      "  2 bad command line\n"
      "  3 bad input file (FILE:LINE:COLUMN: key: what was expected)\n"
      "  4 set-up failed (a valid file describing an impossible problem)\n"
      "  5 results could not be written\n"
      "`trackmpc COMMAND --help` describes each command (docs/cli.md).");

  auto* demo =
      app.add_subcommand("demo", "Run the seed's scenarios end to end, writing into --out");
  std::string out_dir = "out";
  std::vector<std::string> only;
  bool list = false;
  std::string examples = default_examples_dir().string();
  demo->add_option("--out", out_dir, "output directory")->capture_default_str();
  demo->add_option("--examples", examples, "the folder of the example files the demos run")
      ->capture_default_str();
  demo->add_option("--only", only, "run only these demos (names from --list)");
  demo->add_flag("--list", list, "list the demos and exit");
  demo->footer(
      "Example:\n  trackmpc demo --only fig1 --out out   # then /usr/bin/python3 -m trackmpc.plot "
      "out");

  add_campaign_command(app);
  add_check_command(app);
  add_plan_command(app);
  add_run_command(app);
  add_sets_command(app);

  if (const int rc = check_command_name(app, argc, argv); rc >= 0) return rc;
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    // Subcommand callbacks report their exit code this way.
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  if (demo->parsed()) return run_demos(out_dir, only, list, examples);
  return kExitOk;
}
