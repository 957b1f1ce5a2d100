// trackmpc check FILE.yaml: validate a scenario file and print what it would build.
#include <iostream>

#include "cmd_common.hpp"
#include "trackmpc/io.hpp"

namespace trackmpc::apps {

void add_check_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("check", "Validate a scenario or plan file and print what it would build");
  auto file = std::make_shared<std::string>();
  cmd->add_option("FILE", *file, "scenario or plan file (YAML)")->required();
  cmd->footer(
      "Example:\n  trackmpc check examples/fig2_mpc_for_tracking.yaml\n"
      "Sets up everything `run` would (controller, estimator, plant, reference) without\n"
      "simulating and prints the dimensions, controller, horizon, solver, estimator, plant,\n"
      "reference and duration. A bad file gives FILE:LINE:COLUMN: key: what was expected (exit\n"
      "code 3); a valid file that cannot be set up, the same at the key concerned (exit code 4).");
  cmd->callback([file] {
    throw CLI::RuntimeError(guarded("check", [&] {
      const io::FileKind kind = io::file_kind(*file);
      if (kind == io::FileKind::Flight) {
        // The same set-up `run` does for a flight (stack, plan, flight), without flying.
        const io::FlightScenario s = io::load_flight_scenario(*file);
        io::check_flight(s);
        std::cout << io::describe(s) << "ok: " << *file << "\n";
      } else if (kind == io::FileKind::Plan) {
        std::cout << io::describe(io::load_plan(*file)) << "ok: " << *file << "\n";
      } else {
        // A dry run: everything `run` would set up is set up (and rejected at its key).
        const io::Scenario s = io::load_scenario(*file);
        io::check_scenario(s);
        std::cout << io::describe(s) << "ok: " << *file << "\n";
      }
      return kExitOk;
    }));
  });
}

}  // namespace trackmpc::apps
