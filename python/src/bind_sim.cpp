// Python bindings of the sim layer: the closed-loop Trace (numpy arrays, one row per sample).
#include "bindings.hpp"
#include "trackmpc/core.hpp"
#include "trackmpc/sim.hpp"

namespace trackmpc::python {

void bind_sim(py::module_& m) {
  using sim::Trace;
  py::class_<Trace>(m, "Trace",
                    "Record of a closed-loop run: one row per sample (time t_k = k * sample_time).")
      .def_property_readonly("size", &Trace::size, "samples recorded")
      .def("__len__", &Trace::size)
      .def_property_readonly("nx", &Trace::nx)
      .def_property_readonly("nu", &Trace::nu)
      .def_property_readonly("ny", &Trace::ny)
      .def_property_readonly(
          "time", [](const Trace& t) -> Vector { return t.time.head(t.size()); }, "s")
      .def_property_readonly(
          "x", [](const Trace& t) -> Matrix { return t.x.topRows(t.size()); }, "plant states")
      .def_property_readonly(
          "u", [](const Trace& t) -> Matrix { return t.u.topRows(t.size()); }, "applied inputs")
      .def_property_readonly(
          "y", [](const Trace& t) -> Matrix { return t.y.topRows(t.size()); }, "measured outputs")
      .def_property_readonly(
          "r", [](const Trace& t) -> Matrix { return t.r.topRows(t.size()); }, "references")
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
      .def_property_readonly("cost", [](const Trace& t) -> Vector { return t.cost.head(t.size()); })
      .def_property_readonly(
          "solve_time_us", [](const Trace& t) -> Vector { return t.solve_time_us.head(t.size()); },
          "wall time of each controller call, µs")
      .def("failed_steps", &Trace::failed_steps,
           "Number of samples whose controller status is not a success.");
}

}  // namespace trackmpc::python
