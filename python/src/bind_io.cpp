// Python bindings of the io layer: scenario files in, results out.
#include <chrono>
#include <memory>

#include "bindings.hpp"
#include "trackmpc/core.hpp"
#include "trackmpc/io.hpp"

namespace trackmpc::python {

namespace {

// Ctrl-C during a long run (the set-up: interruptible() of bindings.hpp): the closed loop's
// progress callback (called between samples, outside the controller's real-time step) looks at the
// clock and, every 0.1 s, takes the GIL to let Python run its signal handlers; a pending
// KeyboardInterrupt ends the run by an exception.
struct Interrupted {};

sim::ProgressFn interruptible_loop() {
  auto next = std::make_shared<std::chrono::steady_clock::time_point>(
      std::chrono::steady_clock::now() + std::chrono::milliseconds(100));
  return [next](Index, Index) {
    const auto now = std::chrono::steady_clock::now();
    if (now < *next) return;
    *next = now + std::chrono::milliseconds(100);
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw Interrupted{};  // the KeyboardInterrupt stays set
  };
}

/// Scenario files: the Scenario type, loading, parsing and text output.
void bind_scenario(py::module_& m) {
  using io::Scenario;

  py::class_<Scenario>(m, "Scenario",
                       "A parsed and validated scenario file (see docs/scenarios.md).")
      .def_readonly("file", &Scenario::file)
      .def_readonly("name", &Scenario::name)
      .def_readonly("description", &Scenario::description)
      .def_readonly("duration", &Scenario::duration, "s")
      .def_property_readonly("steps", &Scenario::steps, "closed-loop samples")
      .def_property_readonly("nx", [](const Scenario& s) { return s.model.n(); })
      .def_property_readonly("nu", [](const Scenario& s) { return s.model.m(); })
      .def_property_readonly("ny", [](const Scenario& s) { return s.model.p(); })
      .def_property_readonly("sample_time", [](const Scenario& s) { return s.model.sample_time(); })
      .def_property_readonly("A", [](const Scenario& s) { return s.model.A(); })
      .def_property_readonly("B", [](const Scenario& s) { return s.model.B(); })
      .def_property_readonly("C", [](const Scenario& s) { return s.model.C(); })
      .def_property_readonly("D", [](const Scenario& s) { return s.model.D(); })
      .def_property_readonly("x0", [](const Scenario& s) { return s.plant.x0; })
      .def_property_readonly(
          "controller_kind",
          [](const Scenario& s) { return std::string(to_string(s.controller_kind())); })
      .def_property_readonly("horizon", &Scenario::horizon, "N (0 for the target controller)")
      .def_readonly("solver", &Scenario::solver)
      .def(
          "reference_at",
          [](const Scenario& s, double t) {
            Vector r(s.reference.size());  // the controlled outputs (controller.outputs)
            s.reference.value(t, r);
            return r;
          },
          py::arg("t"), "The reference r(t) of the schedule.")
      .def(
          "describe", [](const Scenario& s) { return io::describe(s); },
          "What `trackmpc check` prints.")
      .def("to_json", &io::scenario_json,
           "Every setting as understood (defaults filled in), as JSON text.")
      .def(
          "locate",
          [](const Scenario& s, const std::string& key) {
            const io::SourceLocation l = s.locate(key);
            return py::make_tuple(l.line, l.column);
          },
          py::arg("key_path"), "(line, column) of a key such as 'controller.N' (0, 0 if unknown).")
      .def("__repr__", [](const Scenario& s) {
        return "<trackmpc.Scenario '" + s.name + "' from " + s.file + ">";
      });

  m.def(
      "load_scenario", [](const std::string& path) { return io::load_scenario(path); },
      py::arg("path"),
      "Reads and validates a scenario file; raises trackmpc.ParseError naming file:line:column "
      "and the key.");
  m.def("parse_scenario", &io::parse_scenario, py::arg("text"), py::arg("file") = "<string>",
        "Parses scenario text (file names it in errors and anchors relative CSV paths).");
  m.def(
      "check_scenario",
      [](const Scenario& s) {
        py::gil_scoped_release release;
        io::check_scenario(s);
      },
      py::arg("scenario"),
      "The whole set-up run_scenario would do, without simulating (`trackmpc check`); raises "
      "trackmpc.ParseError at the key the library rejected.");
  m.def("trace_csv", &io::trace_csv, py::arg("trace"), "A Trace as CSV text (trace.csv format).");
  m.def(
      "write_text_atomic",
      [](const std::string& path, const std::string& text) {
        py::gil_scoped_release release;
        io::write_text_atomic(path, text);
      },
      py::arg("path"), py::arg("text"),
      "Writes text via a temporary file and a rename: never a partial file.");
}

/// Running a scenario: its statistics and result.
void bind_scenario_run(py::module_& m) {
  using io::Scenario;

  py::class_<io::TraceStatistics>(m, "TraceStatistics", "Statistics of a closed-loop run.")
      .def_readonly("steps", &io::TraceStatistics::steps)
      .def_readonly("failed_steps", &io::TraceStatistics::failed_steps)
      .def_readonly("max_constraint_violation", &io::TraceStatistics::max_constraint_violation)
      .def_readonly("final_tracking_error", &io::TraceStatistics::final_tracking_error)
      .def_readonly("final_tracking_errors", &io::TraceStatistics::final_tracking_errors,
                    "abs(y_i - r_i) at the last sample, one per controlled output")
      .def_readonly("solve_time_median_us", &io::TraceStatistics::solve_time_median_us)
      .def_readonly("solve_time_max_us", &io::TraceStatistics::solve_time_max_us);
  py::class_<io::RunResult>(m, "RunResult", "What run_scenario returns.")
      .def_readonly("trace", &io::RunResult::trace)
      .def_readonly("statistics", &io::RunResult::statistics)
      .def_readonly("controller_json", &io::RunResult::controller_json,
                    "set-up facts of the controller (JSON text)");
  m.def(
      "run_scenario",
      [](const Scenario& s, const std::string& out_dir) {
        io::RunResult r;
        try {
          py::gil_scoped_release release;
          r = interruptible([&] { return io::run_scenario(s, interruptible_loop()); });
        } catch (const Interrupted&) {
          throw py::error_already_set();  // the pending KeyboardInterrupt; nothing is written
        }
        if (!out_dir.empty()) io::write_run(out_dir, s, r);
        return r;
      },
      py::arg("scenario"), py::arg("out_dir") = "",
      "Builds the scenario's controller and plant and simulates it (the GIL is released); with "
      "out_dir, also writes trace.csv and summary.json there.");
  m.def(
      "compute_sets_json",
      [](const Scenario& s) {
        py::gil_scoped_release release;
        return io::compute_sets_json(s);
      },
      py::arg("scenario"),
      "The controller's sets in the (x1, x2) plane as JSON text (kind 'sets').");
}

/// Plan files (multicopter trajectories): spec, result, loading and running.
void bind_plan(py::module_& m) {
  py::class_<io::PlanSpec>(m, "PlanSpec", "A parsed plan file (multicopter trajectory).")
      .def_readonly("name", &io::PlanSpec::name)
      .def_readonly("file", &io::PlanSpec::file)
      .def_property_readonly(
          "kind", [](const io::PlanSpec& p) { return std::string(io::to_string(p.kind)); })
      .def("describe", [](const io::PlanSpec& p) { return io::describe(p); });
  py::class_<io::PlanResult>(m, "PlanResult", "A generated plan.")
      .def_readonly("samples", &io::PlanResult::samples,
                    "rows t, p(3), v(3), a(3), j(3), thrust, rate")
      .def_readonly("feasible", &io::PlanResult::feasible)
      .def_readonly("summary_json", &io::PlanResult::summary_json);
  m.def(
      "load_plan", [](const std::string& path) { return io::load_plan(path); }, py::arg("path"),
      "Reads and validates a plan file; raises trackmpc.ParseError with file:line:column.");
  m.def(
      "run_plan",
      [](const io::PlanSpec& p, const std::string& out_dir) {
        py::gil_scoped_release release;
        io::PlanResult r = io::run_plan(p);
        if (!out_dir.empty()) io::write_plan(out_dir, p, r);
        return r;
      },
      py::arg("plan"), py::arg("out_dir") = "",
      "Generates the plan (GIL released); with out_dir, writes trajectory.csv and summary.json.");
}

}  // namespace

void bind_io(py::module_& m) {
  bind_scenario(m);
  bind_scenario_run(m);
  bind_plan(m);
  bind_campaign(m);
}

}  // namespace trackmpc::python
