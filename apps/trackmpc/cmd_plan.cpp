// trackmpc plan PLAN.yaml [--out DIR]: generate a multicopter trajectory.
#include <iostream>

#include "cmd_common.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io.hpp"

namespace trackmpc::apps {

void add_plan_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "plan", "Generate a multicopter trajectory (primitive, waypoints or a replanning run)");
  auto file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("PLAN", *file, "plan file (YAML)")->required();
  cmd->add_option("--out", *out, "output directory (default: out/<plan name>)");
  cmd->footer(
      "Example:\n  trackmpc plan examples/plan_waypoints.yaml --out out/plan_waypoints\n"
      "Writes DIR/trajectory.csv (t, p, v, a, j, thrust, rate) and DIR/summary.json (kind\n"
      "\"plan\"). Exit code 1 when the plan violates a limit (input, speed, environment) or a\n"
      "replanning call found no feasible candidate; 3 for a bad file.");
  cmd->callback([file, out] {
    throw CLI::RuntimeError(guarded("plan", [&] {
      expect_file_kind(*file, io::FileKind::Plan, "plan");
      const io::PlanSpec plan = io::load_plan(*file);
      ProgressBar bar("plan " + plan.name, stderr_is_terminal());
      bar.status("planning");
      const io::PlanResult result = io::run_plan(plan);
      bar.finish();
      const std::filesystem::path dir =
          out->empty() ? std::filesystem::path("out") / plan.name : std::filesystem::path(*out);
      try {
        io::write_plan(dir, plan, result);
      } catch (const Error& e) {
        std::cerr << "trackmpc plan: error: " << e.what() << "\n";
        return static_cast<int>(kExitWriteFailed);
      }
      for (const auto& l : result.lines) std::cout << l << "\n";
      std::cout << (result.feasible ? "feasible" : "NOT feasible") << ": wrote " << dir.string()
                << "/{trajectory.csv,summary.json}\n";
      return static_cast<int>(result.feasible ? kExitOk : kExitFailed);
    }));
  });
}

}  // namespace trackmpc::apps
