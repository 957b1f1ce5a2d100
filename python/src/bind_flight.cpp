// Python bindings of the multicopter flight stack (sim/flight.hpp, docs/flight.md): airframes,
// the outer-loop design's settings, make_flight_stack, and Flight, steppable from Python (each
// step() runs one outer sample in C++: estimator, MPC, inner loop, vehicle).
#include <memory>
#include <utility>

#include "bindings.hpp"
#include "trackmpc/multicopter/airframe.hpp"
#include "trackmpc/multicopter/courses.hpp"
#include "trackmpc/sim/flight.hpp"
#include "trackmpc/sim/flight_reference.hpp"

namespace trackmpc::python {

namespace {

void bind_airframe(py::module_& m) {
  using multicopter::Airframe;
  py::class_<Airframe>(m, "Airframe",
                       "A quadrotor in X configuration (docs/flight.md; presets with sources).")
      .def(py::init<>())
      .def_static("quadrotor_1kg", &Airframe::quadrotor_1kg, "RotorS AscTec Pelican, 1 kg")
      .def_static("crazyflie2", &Airframe::crazyflie2, "Bitcraze Crazyflie 2.0, 27 g")
      .def_readwrite("mass", &Airframe::mass)
      .def_readwrite("inertia", &Airframe::inertia)
      .def_readwrite("arm_length", &Airframe::arm_length)
      .def_readwrite("thrust_min", &Airframe::thrust_min)
      .def_readwrite("thrust_max", &Airframe::thrust_max)
      .def_readwrite("motor_time_constant", &Airframe::motor_time_constant)
      .def_readwrite("torque_coefficient", &Airframe::torque_coefficient)
      .def_readwrite("drag", &Airframe::drag)
      .def_readwrite("body_rate_max", &Airframe::body_rate_max)
      .def_readwrite("tilt_max", &Airframe::tilt_max)
      .def_readwrite("thrust_gain", &Airframe::thrust_gain)
      .def("validate", &Airframe::validate)
      .def("hover_thrust", &Airframe::hover_thrust);
}

void bind_settings(py::module_& m) {
  using namespace trackmpc::sim;
  py::enum_<FlightControllerKind>(m, "FlightControllerKind")
      .value("MpcForTracking", FlightControllerKind::MpcForTracking)
      .value("TrackingMpc", FlightControllerKind::TrackingMpc)
      .value("Pid", FlightControllerKind::Pid);

  py::class_<multicopter::TranslationalSettings>(m, "TranslationalSettings",
                                                 "Limits of the outer loop's model (Z).")
      .def(py::init<>())
      .def_readwrite("sample_time", &multicopter::TranslationalSettings::sample_time)
      .def_readwrite("tilt_max", &multicopter::TranslationalSettings::tilt_max)
      .def_readwrite("thrust_fraction", &multicopter::TranslationalSettings::thrust_fraction)
      .def_readwrite("body_rate_fraction", &multicopter::TranslationalSettings::body_rate_fraction)
      .def_readwrite("cone_facets", &multicopter::TranslationalSettings::cone_facets)
      .def_readwrite("terminal_cone_facets",
                     &multicopter::TranslationalSettings::terminal_cone_facets)
      .def_readwrite("velocity_max", &multicopter::TranslationalSettings::velocity_max)
      .def_readwrite("disturbance_max", &multicopter::TranslationalSettings::disturbance_max);

  py::class_<FlightControllerSettings>(m, "FlightControllerSettings")
      .def(py::init<>())
      .def_readwrite("kind", &FlightControllerSettings::kind)
      .def_readwrite("horizon", &FlightControllerSettings::horizon)
      .def_readwrite("disturbance_model", &FlightControllerSettings::disturbance_model)
      .def_readwrite("translational", &FlightControllerSettings::translational)
      .def_readwrite("state_weight", &FlightControllerSettings::state_weight)
      .def_readwrite("input_weight", &FlightControllerSettings::input_weight)
      .def_readwrite("offset_weight", &FlightControllerSettings::offset_weight)
      .def_readwrite("preview", &FlightControllerSettings::preview)
      .def_readwrite("preview_weight", &FlightControllerSettings::preview_weight)
      .def_readwrite("terminal", &FlightControllerSettings::terminal)
      .def_readwrite("lam", &FlightControllerSettings::lambda)
      .def_readwrite("terminal_state_weight", &FlightControllerSettings::terminal_state_weight)
      .def_readwrite("terminal_input_weight", &FlightControllerSettings::terminal_input_weight)
      .def_readwrite("qp_coordinates", &FlightControllerSettings::qp_coordinates);

  py::class_<FlightSettings>(m, "FlightSettings")
      .def(py::init<>())
      .def_readwrite("duration", &FlightSettings::duration)
      .def_readwrite("start", &FlightSettings::start)
      .def_readwrite("mass_scale", &FlightSettings::mass_scale)
      .def_readwrite("inertia_scale", &FlightSettings::inertia_scale)
      .def_readwrite("thrust_scale", &FlightSettings::thrust_scale)
      .def_property(
          "wind_mean", [](const FlightSettings& s) { return s.vehicle.wind.mean; },
          [](FlightSettings& s, const Vector3& v) { s.vehicle.wind.mean = v; })
      .def_property(
          "gust_stddev", [](const FlightSettings& s) { return s.vehicle.wind.gust_stddev; },
          [](FlightSettings& s, const Vector3& v) { s.vehicle.wind.gust_stddev = v; })
      .def_property(
          "wind_seed", [](const FlightSettings& s) { return s.vehicle.wind.seed; },
          [](FlightSettings& s, std::uint64_t v) { s.vehicle.wind.seed = v; });
}

py::dict metrics_dict(const sim::FlightMetrics& m) {
  py::dict d;
  d["samples"] = m.samples;
  d["rms_position_error"] = m.rms_position_error;
  d["max_position_error"] = m.max_position_error;
  d["final_position_error"] = m.final_position_error;
  d["saturated_time"] = m.saturated_time;
  d["max_tilt"] = m.max_tilt;
  d["max_body_rate_xy"] = m.max_body_rate_xy;
  d["max_thrust"] = m.max_thrust;
  d["failed_steps"] = m.failed_steps;
  d["fallback_steps"] = m.fallback_steps;
  d["solve_time_median_us"] = m.solve_time_median_us;
  d["solve_time_max_us"] = m.solve_time_max_us;
  d["rms_disturbance_error"] = m.rms_disturbance_error;
  return d;
}

/// A Flight that owns what it flies with (stack and plan), for Python's lifetime rules.
struct PyFlight {
  std::shared_ptr<sim::FlightStack> stack;
  std::unique_ptr<sim::Flight> flight;
};

void bind_flight_loop(py::module_& m) {
  using namespace trackmpc::sim;
  py::class_<FlightStack, std::shared_ptr<FlightStack>>(
      m, "FlightStack", "The outer controller, its design and estimator (make_flight_stack).")
      .def_property_readonly("controller_name",
                             [](const FlightStack& s) { return s.controller->name(); })
      .def_property_readonly("jerk_max", [](const FlightStack& s) { return s.design.jerk_max; })
      .def_property_readonly("has_estimator",
                             [](const FlightStack& s) { return s.estimator != nullptr; });
  m.def(
      "make_flight_stack",
      [](const multicopter::Airframe& a, const FlightControllerSettings& s) {
        return std::make_shared<FlightStack>(make_flight_stack(a, s));
      },
      py::arg("airframe"), py::arg("settings") = FlightControllerSettings{},
      "Builds the outer controller (the MPCs compute Γ here: tens of seconds).");
  m.def(
      "figure_eight_reference",
      [](const std::shared_ptr<FlightStack>& stack, double a, double b, double height,
         double aggressiveness) {
        multicopter::MinimumSnapSettings ms;
        ms.aggressiveness = aggressiveness;
        const Matrix w = multicopter::figure_eight(Vector3(0.0, 0.0, height), a, b);
        const auto plan = multicopter::minimum_snap_plan(w, stack->design.limits, ms);
        const double T = plan.trajectory.total_duration();
        return py::make_tuple(
            flat_reference(plan.trajectory, stack->design.model.sample_time(), T + 2.0), T);
      },
      py::arg("stack"), py::arg("a") = 3.0, py::arg("b") = 1.5, py::arg("height") = 1.5,
      py::arg("aggressiveness") = 1.0,
      "(Reference of (p, v, a), plan duration) of a minimum-snap figure-eight at the stack's "
      "limits.");
  py::class_<PyFlight>(m, "Flight",
                       "A planned trajectory flown by the stack over the nonlinear "
                       "vehicle; step() runs one outer sample in C++.")
      .def(py::init([](const multicopter::Airframe& a, std::shared_ptr<FlightStack> stack,
                       mpc::Reference plan, const FlightSettings& s) {
             PyFlight f{std::move(stack), nullptr};
             f.flight = std::make_unique<Flight>(a, *f.stack, std::move(plan), s);
             return f;
           }),
           py::arg("airframe"), py::arg("stack"), py::arg("plan"), py::arg("settings"))
      .def(
          "step", [](PyFlight& f) { return f.flight->step(); },
          "one outer sample; Status.Working while samples remain")
      .def("run", [](PyFlight& f) { f.flight->run(); })
      .def_property_readonly("sample", [](const PyFlight& f) { return f.flight->sample(); })
      .def_property_readonly("steps", [](const PyFlight& f) { return f.flight->steps(); })
      .def_property_readonly(
          "trace", [](const PyFlight& f) -> const Trace& { return f.flight->trace(); },
          py::return_value_policy::reference_internal)
      .def("metrics", [](const PyFlight& f) { return metrics_dict(f.flight->metrics()); })
      .def_property_readonly("position", [](PyFlight& f) { return f.flight->vehicle().position(); })
      .def_property_readonly("true_disturbance", [](const PyFlight& f) {
        Matrix d(static_cast<Index>(f.flight->diagnostics().size()), 3);
        for (Index k = 0; k < d.rows(); ++k) {
          d.row(k) = f.flight->diagnostics()[static_cast<std::size_t>(k)].disturbance.transpose();
        }
        return d;
      });
}

}  // namespace

void bind_flight(py::module_& m) {
  bind_airframe(m);
  bind_settings(m);
  bind_flight_loop(m);
}

}  // namespace trackmpc::python
