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
      "Prints the dimensions, controller, horizon, solver, estimator, plant, reference and\n"
      "duration; a bad file gives FILE:LINE:COLUMN: key: what was expected (exit code 3).");
  cmd->callback([file] {
    throw CLI::RuntimeError(guarded("check", [&] {
      if (io::is_plan_file(*file)) {
        std::cout << io::describe(io::load_plan(*file)) << "ok: " << *file << "\n";
      } else {
        std::cout << io::describe(io::load_scenario(*file)) << "ok: " << *file << "\n";
      }
      return kExitOk;
    }));
  });
}

}  // namespace trackmpc::apps
