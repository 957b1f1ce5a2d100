// Python bindings of the sim layer: the simulated plants, the closed loop (plant + optional
// offset-free estimator + any Controller tracking a Reference) and its Trace (numpy arrays, one
// row per sample).
#include <pybind11/functional.h>

#include <optional>
#include <utility>
#include <vector>

#include "bindings.hpp"
#include "trackmpc/core.hpp"
#include "trackmpc/estimation.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/sim.hpp"

namespace trackmpc::python {

namespace {
Vector or_empty(const std::optional<Vector>& v) {
  return v ? *v : Vector();
}

/// The simulated plants and their disturbance signals.
void bind_plants(py::module_& m) {
  using namespace trackmpc::sim;

  py::class_<DisturbanceSignal>(m, "DisturbanceSignal",
                                "w(k) = 0 for k < start, value + slope (k - start) from start on.")
      .def(py::init([](Vector value, std::optional<Vector> slope, Index start) {
             return DisturbanceSignal{std::move(value), or_empty(slope), start};
           }),
           py::arg("value"), py::arg("slope") = py::none(), py::arg("start") = 0)
      .def_static("constant", &DisturbanceSignal::constant, py::arg("value"))
      .def_static("step", &DisturbanceSignal::step, py::arg("value"), py::arg("start"))
      .def_static("ramp", &DisturbanceSignal::ramp, py::arg("slope_per_sample"), py::arg("start"))
      .def_readwrite("value", &DisturbanceSignal::value)
      .def_readwrite("slope", &DisturbanceSignal::slope)
      .def_readwrite("start", &DisturbanceSignal::start)
      .def_property_readonly("size", &DisturbanceSignal::size)
      .def("at", &DisturbanceSignal::at, py::arg("k"));

  py::class_<Plant>(m, "Plant", "Abstract simulated plant (LtiPlant, CstrPlant).")
      .def_property_readonly("nx", &Plant::nx)
      .def_property_readonly("nu", &Plant::nu)
      .def_property_readonly("ny", &Plant::ny)
      .def("state", &Plant::state, "the true state x(k)")
      .def("output", &Plant::output, "the measured y(k) (noise included)")
      .def("step", &Plant::step, py::arg("u"), "apply u(k) for one sample")
      .def_property_readonly("sample", &Plant::sample, "k, the number of steps taken");

  py::class_<LtiPlant, Plant>(m, "LtiPlant",
                              "x+ = A x + B u + sum Bw w(k) (+ process noise), y = C x + D u_held "
                              "+ sum Dw w(k) + v(k), with the plant's own (A, B, C, D).")
      .def(py::init([](model::LinearModel mdl, std::optional<Vector> x0) {
             return new LtiPlant(std::move(mdl), or_empty(x0));
           }),
           py::arg("model"), py::arg("x0") = py::none())
      .def(
          "add_disturbance",
          [](LtiPlant& p, DisturbanceSignal s, Matrix Bw, std::optional<Matrix> Dw) {
            p.add_disturbance(std::move(s), std::move(Bw), Dw ? *Dw : Matrix());
          },
          py::arg("signal"), py::arg("Bw"), py::arg("Dw") = py::none())
      .def("set_measurement_noise", &LtiPlant::set_measurement_noise, py::arg("stddev"),
           py::arg("seed"))
      .def("set_process_noise", &LtiPlant::set_process_noise, py::arg("stddev"), py::arg("seed"))
      .def("reset", &LtiPlant::reset, py::arg("x0"), "Sets the state; the sample counter is 0.")
      .def_property_readonly("model", &LtiPlant::model);

  py::class_<CstrParameters>(m, "CstrParameters",
                             "The CSTR of Pannocchia & Rawlings (2003), time unit min.")
      .def(py::init<>())
      .def_readwrite("F0", &CstrParameters::F0)
      .def_readwrite("T0", &CstrParameters::T0)
      .def_readwrite("c0", &CstrParameters::c0)
      .def_readwrite("r", &CstrParameters::r)
      .def_readwrite("k0", &CstrParameters::k0)
      .def_readwrite("E_over_R", &CstrParameters::E_over_R)
      .def_readwrite("U", &CstrParameters::U)
      .def_readwrite("rho", &CstrParameters::rho)
      .def_readwrite("Cp", &CstrParameters::Cp)
      .def_readwrite("dH", &CstrParameters::dH);
  py::class_<CstrPlant, Plant>(m, "CstrPlant",
                               "The nonlinear CSTR (RK4); state and output in absolute units.")
      .def(py::init([](CstrParameters p, std::optional<Vector> x0, double dt, int substeps) {
             return new CstrPlant(p, or_empty(x0), dt, substeps);
           }),
           py::arg("parameters") = CstrParameters{}, py::arg("x0") = py::none(),
           py::arg("sample_time") = 1.0, py::arg("substeps") = 20)
      .def("add_inlet_flow_disturbance", &CstrPlant::add_inlet_flow_disturbance, py::arg("signal"))
      .def("set_measurement_noise", &CstrPlant::set_measurement_noise, py::arg("stddev"),
           py::arg("seed"))
      .def("reset", &CstrPlant::reset, py::arg("x0"))
      .def("inlet_flow", &CstrPlant::inlet_flow, py::arg("k"))
      .def_property_readonly("sample_time", &CstrPlant::sample_time);
}

/// The Trace of a closed-loop run.
void bind_trace(py::module_& m) {
  using namespace trackmpc::sim;

  py::class_<Trace>(m, "Trace",
                    "Record of a closed-loop run: one row per sample (time t_k = k * sample_time).")
      .def_property_readonly("size", &Trace::size, "samples recorded")
      .def("__len__", &Trace::size)
      .def_property_readonly("capacity", &Trace::capacity)
      .def_property_readonly("nx", &Trace::nx)
      .def_property_readonly("nu", &Trace::nu)
      .def_property_readonly("ny", &Trace::ny)
      .def_property_readonly("nx_hat", &Trace::nx_hat)
      .def_property_readonly("nd", &Trace::nd)
      .def_property_readonly(
          "time", [](const Trace& t) -> Vector { return t.time.head(t.size()); }, "s")
      .def_property_readonly(
          "x", [](const Trace& t) -> Matrix { return t.x.topRows(t.size()); }, "plant states")
      .def_property_readonly(
          "x_end", [](const Trace& t) -> Vector { return t.x_end; },
          "the plant state after the last recorded step")
      .def_property_readonly(
          "u", [](const Trace& t) -> Matrix { return t.u.topRows(t.size()); }, "applied inputs")
      .def_property_readonly(
          "y", [](const Trace& t) -> Matrix { return t.y.topRows(t.size()); }, "measured outputs")
      .def_property_readonly(
          "r", [](const Trace& t) -> Matrix { return t.r.topRows(t.size()); }, "references")
      .def_property_readonly(
          "x_s", [](const Trace& t) -> Matrix { return t.x_s.topRows(t.size()); },
          "the (artificial) steady states the controller steered to")
      .def_property_readonly(
          "r_a", [](const Trace& t) -> Matrix { return t.r_a.topRows(t.size()); },
          "artificial references (the y_s the controller steers to)")
      .def_property_readonly(
          "x_hat", [](const Trace& t) -> Matrix { return t.x_hat.topRows(t.size()); },
          "state estimates (0 columns without an estimator)")
      .def_property_readonly(
          "d_hat", [](const Trace& t) -> Matrix { return t.d_hat.topRows(t.size()); },
          "disturbance estimates")
      .def_property_readonly(
          "status",
          [](const Trace& t) {
            return std::vector<Status>(t.status.begin(), t.status.begin() + t.size());
          },
          "controller status per sample")
      .def_property_readonly(
          "fallback",
          [](const Trace& t) {
            return std::vector<mpc::Fallback>(t.fallback.begin(), t.fallback.begin() + t.size());
          },
          "the controller's fallback per sample")
      .def_property_readonly(
          "iterations",
          [](const Trace& t) {
            return std::vector<int>(t.iterations.begin(), t.iterations.begin() + t.size());
          },
          "QP iterations of each controller call")
      .def_property_readonly("cost", [](const Trace& t) -> Vector { return t.cost.head(t.size()); })
      .def_property_readonly(
          "solve_time_us", [](const Trace& t) -> Vector { return t.solve_time_us.head(t.size()); },
          "wall time of each controller call, µs")
      .def("failed_steps", &Trace::failed_steps,
           "Number of samples whose controller status is not a success.")
      .def("solve_time_median_us", &Trace::solve_time_median_us)
      .def("solve_time_max_us", &Trace::solve_time_max_us);
}

/// The closed loop and its settings.
void bind_closed_loop(py::module_& m) {
  using namespace trackmpc::sim;

  py::class_<ClosedLoopSettings>(m, "ClosedLoopSettings")
      .def(py::init([](Index steps, double sample_time, Index preview, std::optional<Vector> x_op,
                       std::optional<Vector> u_op, std::optional<Vector> y_op) {
             ClosedLoopSettings s;
             s.steps = steps;
             s.sample_time = sample_time;
             s.preview = preview;
             s.x_op = or_empty(x_op);
             s.u_op = or_empty(u_op);
             s.y_op = or_empty(y_op);
             return s;
           }),
           py::arg("steps") = 0, py::arg("sample_time") = 1.0, py::arg("preview") = -1,
           py::arg("x_op") = py::none(), py::arg("u_op") = py::none(), py::arg("y_op") = py::none())
      .def_readwrite("steps", &ClosedLoopSettings::steps, "samples to run (>= 1)")
      .def_readwrite("sample_time", &ClosedLoopSettings::sample_time,
                     "s; the reference is read at t = k * sample_time")
      .def_readwrite("preview", &ClosedLoopSettings::preview,
                     "reference samples beyond r(k); -1: the controller's preview")
      .def_readwrite("x_op", &ClosedLoopSettings::x_op)
      .def_readwrite("u_op", &ClosedLoopSettings::u_op)
      .def_readwrite("y_op", &ClosedLoopSettings::y_op);

  py::class_<ClosedLoop>(
      m, "ClosedLoop",
      "plant + optional OffsetFreeEstimator + any Controller tracking a Reference, one sample at "
      "a time: `while loop.step() == Status.Working: ...`, or `loop.run()`. The loop keeps the "
      "plant, controller and estimator alive; step() and run() release the GIL.")
      .def(py::init([](Plant& plant, mpc::Controller& controller, mpc::Reference reference,
                       const ClosedLoopSettings& settings,
                       estimation::OffsetFreeEstimator* estimator) {
             return new ClosedLoop(plant, controller, std::move(reference), settings, estimator);
           }),
           py::arg("plant"), py::arg("controller"), py::arg("reference"), py::arg("settings"),
           py::arg("estimator") = nullptr, py::keep_alive<1, 2>(), py::keep_alive<1, 3>(),
           py::keep_alive<1, 6>())
      .def("step", &ClosedLoop::step, py::call_guard<py::gil_scoped_release>(),
           "One sample: Status.Working while samples remain, Status.Ok once the last is recorded.")
      .def("run", &ClosedLoop::run, py::arg("progress") = ProgressFn{},
           py::call_guard<py::gil_scoped_release>(), py::return_value_policy::reference_internal,
           "All remaining samples; progress(done, total) is called after each. Returns the trace.")
      .def_property_readonly("trace", &ClosedLoop::trace,
                             py::return_value_policy::reference_internal)
      .def("take_trace", &ClosedLoop::take_trace,
           "Moves the trace out (the loop is finished afterwards).")
      .def_property_readonly("sample", &ClosedLoop::sample, "samples done")
      .def_property_readonly("steps", &ClosedLoop::steps)
      .def_property_readonly("reference", &ClosedLoop::reference,
                             py::return_value_policy::reference_internal);
}

}  // namespace

void bind_sim(py::module_& m) {
  bind_plants(m);
  bind_trace(m);
  bind_closed_loop(m);
}

}  // namespace trackmpc::python
