// Python bindings of the time-optimal jerk-limited rest-to-rest motion (multicopter/jerk_limited).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bind_multicopter_poly.hpp"
#include "trackmpc/multicopter/jerk_limited.hpp"

namespace trackmpc::python {

namespace py = pybind11;
using namespace trackmpc::multicopter;

void bind_jerk_limited(py::module_& m) {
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

  py::class_<JerkLimitedTrajectory>(
      m, "JerkLimitedTrajectory",
      "Time-optimal jerk-limited motion of three axes from rest to rest, arriving together.")
      .def(py::init<>())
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
      .def_property_readonly("limiting_axis", &JerkLimitedTrajectory::limiting_axis)
      .def(
          "axis",
          [](const JerkLimitedTrajectory& t, int k) {
            if (k < 0 || k > 2)
              throw py::index_error("axis: expected 0, 1 or 2, got " + std::to_string(k));
            return t.axis(k);
          },
          py::arg("k"))
      .def(
          "sample",
          [](const JerkLimitedTrajectory& traj, const Eigen::VectorXd& t) {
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

}  // namespace trackmpc::python
