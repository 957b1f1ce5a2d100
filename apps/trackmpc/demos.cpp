#include "demos.hpp"

#include <algorithm>
#include <iostream>

#include "cmd_common.hpp"

namespace trackmpc::apps {
namespace {

// One demo into OUT/<name>/: its files, each run as `trackmpc run` runs it.
int run_demo(const Demo& d, const std::filesystem::path& dir,
             const std::filesystem::path& examples_dir) {
  int worst = kExitOk;
  for (const std::string& f : d.files) {
    const std::filesystem::path file = examples_dir / f;
    const std::filesystem::path out =
        d.files.size() == 1 ? dir : dir / std::filesystem::path(f).stem();
    std::cout << "  $ trackmpc run " << file.string() << " --out " << out.string() << "\n";
    const int rc =
        guarded("demo", [&] { return run_file(file.string(), out.string(), false, std::cout); });
    worst = std::max(worst, rc);
  }
  return worst;
}

}  // namespace

std::vector<Demo> registered_demos() {
  std::vector<Demo> demos = {
      {"fig1",
       "seed Fig. 1: feasible sets of the tracking MPC (6), N = 3 and 10, and the loss of "
       "feasibility when the setpoint changes",
       10,
       {"fig1_tracking_mpc.yaml"}},
      {"fig2",
       "seed Fig. 2: MPC for tracking (8), its feasible set X_3^t and the closed loop with "
       "r = 4.5 then -2, with the artificial reference",
       11,
       {"fig2_mpc_for_tracking.yaml"}},
      {"periodic",
       "MPC for tracking periodic references (Limon 2016) and harmonic MPC: square wave and an "
       "unreachable sinusoid on the seed's double integrator",
       25,
       {"periodic_tracking.yaml"}},
      {"offset_free_mpc",
       "offset-free MPC for tracking under plant mismatch and a constant unmeasured "
       "disturbance, with and without a disturbance model",
       41,
       {"offset_free.yaml"}},
      {"offset_free",
       "offset-free control of the nonlinear CSTR of Pannocchia & Rawlings (2003) with and "
       "without an adequate disturbance model",
       40,
       {"cstr_offset_free.yaml"}},
      {"waypoints",
       "minimum-snap trajectory through 8 waypoints, time allocation and scaling to "
       "thrust/body-rate limits",
       60,
       {"plan_courtyard.yaml"}},
      {"replanning",
       "multicopter chasing a moving goal, then an emergency stop, replanning motion "
       "primitives at 100 Hz",
       61,
       {"plan_chase.yaml"}},
      {"quadrotor",
       "MPC for tracking flying a nonlinear quadrotor: hover in wind, figure-eight vs a "
       "PX4-style PID, a too-fast plan, replanning",
       70,
       {"quadrotor_flights.yaml"}},
  };
  std::sort(demos.begin(), demos.end(), [](const Demo& a, const Demo& b) {
    return a.order != b.order ? a.order < b.order : a.name < b.name;
  });
  return demos;
}

std::filesystem::path default_examples_dir() {
  return TRACKMPC_EXAMPLES_DIR;
}

int run_demos(const std::string& out_dir, const std::vector<std::string>& only, bool list,
              const std::filesystem::path& examples_dir) {
  const auto demos = registered_demos();
  if (list) {
    for (const auto& d : demos) {
      std::cout << d.name << "\t" << d.description;
      for (const auto& f : d.files) std::cout << (&f == &d.files.front() ? "\t" : " ") << f;
      std::cout << "\n";
    }
    return kExitOk;
  }
  for (const auto& name : only) {
    const bool known =
        std::any_of(demos.begin(), demos.end(), [&](const Demo& d) { return d.name == name; });
    if (!known) {
      std::cerr << "trackmpc demo: error: no demo named '" << name << "' (see --list)\n";
      return kExitUsage;
    }
  }
  std::error_code dir_ec;
  if (!std::filesystem::is_directory(examples_dir, dir_ec)) {
    std::cerr << "trackmpc demo: error: --examples " << examples_dir.string()
              << ": not a folder (expected the folder of the example files, e.g. examples/)\n";
    return kExitUsage;
  }
  int failures = 0;
  for (const auto& d : demos) {
    if (!only.empty() && std::find(only.begin(), only.end(), d.name) == only.end()) continue;
    const std::filesystem::path dir = std::filesystem::path(out_dir) / d.name;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
      std::cerr << "trackmpc demo: error: " << dir.string()
                << ": cannot create the output directory (" << ec.message() << ")\n";
      return kExitWriteFailed;
    }
    std::cout << "== " << d.name << ": " << d.description << "\n";
    const int rc = run_demo(d, dir, examples_dir);
    if (rc != kExitOk) {
      std::filesystem::remove(dir, ec);  // only if still empty: nothing half-made is left
      std::cerr << "demo " << d.name << " failed (exit code " << rc << ")\n";
      ++failures;
    }
  }
  return failures == 0 ? kExitOk : kExitFailed;
}

}  // namespace trackmpc::apps
