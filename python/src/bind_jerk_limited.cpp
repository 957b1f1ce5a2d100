// Python bindings of the time-optimal jerk-limited motion: rest to rest (multicopter/jerk_limited)
// and between arbitrary states (multicopter/jerk_limited_state).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bind_multicopter_poly.hpp"
#include "trackmpc/multicopter/jerk_limited.hpp"
#include "trackmpc/multicopter/jerk_limited_state.hpp"

namespace trackmpc::python {

namespace py = pybind11;
using namespace trackmpc::multicopter;

namespace {

std::array<KinematicState, 3> states(const Vector3& p, const Vector3& v, const Vector3& a) {
  std::array<KinematicState, 3> s;
  for (int k = 0; k < 3; ++k) s[static_cast<std::size_t>(k)] = {p(k), v(k), a(k)};
  return s;
}

/// axis(k) and sample(t) of a three-axis jerk-limited trajectory (rest to rest or between states).
template <class Trajectory>
void def_axis_and_sample(py::class_<Trajectory>& c) {
  c.def(
       "axis",
       [](const Trajectory& t, int k) {
         if (k < 0 || k > 2)
           throw py::index_error("axis: expected 0, 1 or 2, got " + std::to_string(k));
         return t.axis(k);
       },
       py::arg("k"))
      .def(
          "sample",
          [](const Trajectory& traj, const Eigen::VectorXd& t) {
            if (!traj.valid()) throw py::value_error("sample: the trajectory is not planned");
            return sample_kinematics(
                t, [&](Eigen::Index i, double ti, Vector3& p, Vector3& v, Vector3& a, Vector3& j) {
                  if (traj.evaluate(ti, p, v, a, j) != Status::Ok) {
                    throw py::value_error("sample: t[" + std::to_string(i) + "] is NaN");
                  }
                });
          },
          py::arg("t"), "Arrays (len(t) x 3) of position, velocity, acceleration and jerk.");
}

void bind_state_axis(py::module_& m) {
  py::class_<StateLimits>(m, "StateLimits",
                          "Per-axis limits v_min ≤ v ≤ v_max, |a| ≤ a_max, |j| ≤ j_max.")
      .def(py::init([](double v_max, double a_max, double j_max, std::optional<double> v_min) {
             return StateLimits{v_max, v_min ? *v_min : -v_max, a_max, j_max};
           }),
           py::arg("v_max"), py::arg("a_max"), py::arg("j_max"), py::arg("v_min") = py::none(),
           "v_min defaults to −v_max.")
      .def_readwrite("v_max", &StateLimits::v_max)
      .def_readwrite("v_min", &StateLimits::v_min)
      .def_readwrite("a_max", &StateLimits::a_max)
      .def_readwrite("j_max", &StateLimits::j_max);
  py::class_<KinematicState>(m, "KinematicState", "Position, velocity, acceleration of one axis.")
      .def(py::init([](double p, double v, double a) {
             return KinematicState{p, v, a};
           }),
           py::arg("p") = 0.0, py::arg("v") = 0.0, py::arg("a") = 0.0)
      .def_readwrite("p", &KinematicState::p)
      .def_readwrite("v", &KinematicState::v)
      .def_readwrite("a", &KinematicState::a);
  py::enum_<JerkVerdict>(m, "JerkVerdict", "Why a jerk-limited plan failed.")
      .value("Ok", JerkVerdict::Ok)
      .value("InvalidInput", JerkVerdict::InvalidInput)
      .value("InvalidLimits", JerkVerdict::InvalidLimits)
      .value("StartOutsideLimits", JerkVerdict::StartOutsideLimits)
      .value("TargetOutsideLimits", JerkVerdict::TargetOutsideLimits)
      .value("Unreachable", JerkVerdict::Unreachable)
      .value("DurationBlocked", JerkVerdict::DurationBlocked)
      .value("NoProfileFound", JerkVerdict::NoProfileFound)
      .def_property_readonly("text", [](JerkVerdict v) { return std::string(to_string(v)); });
  py::enum_<Synchronization>(m, "Synchronization", "How the axes of a StateTrajectory arrive.")
      .value("Time", Synchronization::Time)
      .value("Phase", Synchronization::Phase)
      .value("None_", Synchronization::None);
  py::class_<StateAxis>(m, "StateAxis",
                        "One axis between arbitrary states: the minimum-time profile (step 1), "
                        "its blocked intervals and profiles of a given duration (step 2).")
      .def(py::init<>())
      .def("plan", &StateAxis::plan, py::arg("start"), py::arg("target"), py::arg("limits"),
           "Step 1; returns Status (the reason of a failure is .verdict).")
      .def("plan_duration", &StateAxis::plan_duration, py::arg("duration"),
           "Step 2: a profile of exactly this duration; returns Status.")
      .def("duration_feasible", &StateAxis::duration_feasible, py::arg("duration"))
      .def_property_readonly("valid", &StateAxis::valid)
      .def_property_readonly("verdict", &StateAxis::verdict)
      .def_property_readonly("minimum_duration", &StateAxis::minimum_duration)
      .def_property_readonly("duration", &StateAxis::duration)
      .def_property_readonly("blocked_intervals",
                             [](const StateAxis& ax) {
                               std::vector<std::pair<double, double>> out;
                               for (int i = 0; i < ax.blocked_count(); ++i)
                                 out.emplace_back(ax.blocked(i).begin, ax.blocked(i).end);
                               return out;
                             })
      .def_property_readonly("brake_duration", &StateAxis::brake_duration,
                             "Duration of the brake that brings a start outside the limits in.")
      .def_property_readonly("phase_durations", [](const StateAxis& ax) { return ax.profile().t; })
      .def_property_readonly("phase_jerks", [](const StateAxis& ax) { return ax.profile().j; })
      .def(
          "sample",
          [](const StateAxis& ax, const Eigen::VectorXd& t) {
            if (!ax.valid()) throw py::value_error("sample: the axis is not planned");
            Eigen::MatrixXd out(t.size(), 4);
            for (Eigen::Index i = 0; i < t.size(); ++i) {
              AxisState s;
              if (ax.evaluate(t[i], s) != Status::Ok)
                throw py::value_error("sample: t[" + std::to_string(i) + "] is NaN");
              out.row(i) << s.p, s.v, s.a, s.j;
            }
            return out;
          },
          py::arg("t"), "Array (len(t) x 4) of position, velocity, acceleration, jerk.");
}

void bind_state_trajectory(py::module_& m) {
  py::class_<StateTrajectory> c(m, "StateTrajectory",
                                "Time-optimal jerk-limited motion of three axes between arbitrary "
                                "states (position, velocity, acceleration), arriving together.");
  c.def(py::init<>())
      .def(
          "plan",
          [](StateTrajectory& t, const Vector3& p0, const Vector3& v0, const Vector3& a0,
             const Vector3& p1, const Vector3& v1, const Vector3& a1,
             const std::array<StateLimits, 3>& limits, Synchronization sync) {
            return t.plan(states(p0, v0, a0), states(p1, v1, a1), limits, sync);
          },
          py::arg("p0"), py::arg("v0"), py::arg("a0"), py::arg("p1"), py::arg("v1"), py::arg("a1"),
          py::arg("limits"), py::arg("sync") = Synchronization::Time,
          "Per-axis limits; returns Status (.verdict and .failed_axis say why and where).")
      .def(
          "plan",
          [](StateTrajectory& t, const Vector3& p0, const Vector3& v0, const Vector3& a0,
             const Vector3& p1, const Vector3& v1, const Vector3& a1, const StateLimits& limits,
             Synchronization sync) {
            return t.plan(states(p0, v0, a0), states(p1, v1, a1), limits, sync);
          },
          py::arg("p0"), py::arg("v0"), py::arg("a0"), py::arg("p1"), py::arg("v1"), py::arg("a1"),
          py::arg("limits"), py::arg("sync") = Synchronization::Time,
          "The same limits on every axis.")
      .def_property_readonly("valid", &StateTrajectory::valid)
      .def_property_readonly("verdict", &StateTrajectory::verdict)
      .def_property_readonly("failed_axis", &StateTrajectory::failed_axis)
      .def_property_readonly("duration", &StateTrajectory::duration)
      .def_property_readonly("limiting_axis", &StateTrajectory::limiting_axis)
      .def_property_readonly("skipped_blocked_interval", &StateTrajectory::skipped_blocked_interval)
      .def_property_readonly("phase_synchronized", &StateTrajectory::phase_synchronized);
  def_axis_and_sample(c);
}

}  // namespace

void bind_jerk_limited(py::module_& m) {
  bind_state_axis(m);
  bind_state_trajectory(m);
  py::class_<JerkLimits>(m, "JerkLimits", "Per-axis limits |v| ≤ v_max, |a| ≤ a_max, |j| ≤ j_max.")
      .def(py::init([](double v, double a, double j) {
             return JerkLimits{v, a, j};
           }),
           py::arg("v_max"), py::arg("a_max"), py::arg("j_max"))
      .def_readwrite("v_max", &JerkLimits::v_max)
      .def_readwrite("a_max", &JerkLimits::a_max)
      .def_readwrite("j_max", &JerkLimits::j_max);

  py::class_<JerkLimitedAxis>(m, "JerkLimitedAxis", "One axis of a JerkLimitedTrajectory.")
      .def_property_readonly("minimum_duration", &JerkLimitedAxis::minimum_duration)
      .def_property_readonly("duration", &JerkLimitedAxis::duration)
      .def_property_readonly("segment_durations", &JerkLimitedAxis::segment_durations)
      .def_property_readonly("reaches_velocity_limit", &JerkLimitedAxis::reaches_velocity_limit)
      .def_property_readonly("reaches_acceleration_limit",
                             &JerkLimitedAxis::reaches_acceleration_limit);

  py::class_<JerkLimitedTrajectory> rest_to_rest(
      m, "JerkLimitedTrajectory",
      "Time-optimal jerk-limited motion of three axes from rest to rest, arriving together.");
  rest_to_rest.def(py::init<>())
      .def(
          "plan",
          [](JerkLimitedTrajectory& t, const Vector3& p0, const Vector3& p1,
             const JerkLimits& limits) { return t.plan(p0, p1, limits); },
          py::arg("p0"), py::arg("p1"), py::arg("limits"),
          "Plans with the same limits on every axis; returns Status.Ok or Status.InvalidInput.")
      .def(
          "plan",
          [](JerkLimitedTrajectory& t, const Vector3& p0, const Vector3& p1,
             const std::array<JerkLimits, 3>& limits) { return t.plan(p0, p1, limits); },
          py::arg("p0"), py::arg("p1"), py::arg("limits"), "Plans with per-axis limits.")
      .def_property_readonly("valid", &JerkLimitedTrajectory::valid)
      .def_property_readonly("duration", &JerkLimitedTrajectory::duration)
      .def_property_readonly("limiting_axis", &JerkLimitedTrajectory::limiting_axis);
  def_axis_and_sample(rest_to_rest);
}

}  // namespace trackmpc::python
