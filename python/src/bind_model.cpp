// Python bindings of the model layer: LinearModel, ZOH, structural tests, DARE/LQR/Lyapunov.
#include "bindings.hpp"
#include "trackmpc/model.hpp"

namespace trackmpc::python {

void bind_model(py::module_& m) {
  using namespace trackmpc::model;
  py::class_<LinearModel>(m, "LinearModel",
                          "Discrete-time LTI model x+ = A x + B u, y = C x + D u (immutable).")
      .def(py::init<Matrix, Matrix, Matrix, Matrix, double>(), py::arg("A"), py::arg("B"),
           py::arg("C"), py::arg("D") = Matrix(), py::arg("sample_time") = 1.0,
           "Validates shapes and finiteness; an empty D means zeros (p x m).")
      .def_static("from_continuous", &LinearModel::from_continuous, py::arg("Ac"), py::arg("Bc"),
                  py::arg("C"), py::arg("D") = Matrix(), py::arg("sample_time"),
                  "Zero-order-hold discretisation of dx/dt = Ac x + Bc u.")
      .def_property_readonly("A", &LinearModel::A)
      .def_property_readonly("B", &LinearModel::B)
      .def_property_readonly("C", &LinearModel::C)
      .def_property_readonly("D", &LinearModel::D)
      .def_property_readonly("n", &LinearModel::n)
      .def_property_readonly("m", &LinearModel::m)
      .def_property_readonly("p", &LinearModel::p)
      .def_property_readonly("sample_time", &LinearModel::sample_time)
      .def("__repr__", [](const LinearModel& s) {
        return "LinearModel(n=" + std::to_string(s.n()) + ", m=" + std::to_string(s.m()) +
               ", p=" + std::to_string(s.p()) + ", sample_time=" + std::to_string(s.sample_time()) +
               ")";
      });

  m.def("discretize_zoh", &discretize_zoh, py::arg("Ac"), py::arg("Bc"), py::arg("dt"),
        "(A, B) of the zero-order-hold discretisation with period dt.");

  m.def("uncontrollable_modes", &uncontrollable_modes, py::arg("A"), py::arg("B"),
        py::arg("tol") = 1e-9);
  m.def("unobservable_modes", &unobservable_modes, py::arg("A"), py::arg("C"),
        py::arg("tol") = 1e-9);
  m.def("is_controllable", &is_controllable, py::arg("A"), py::arg("B"), py::arg("tol") = 1e-9);
  m.def("is_stabilizable", &is_stabilizable, py::arg("A"), py::arg("B"), py::arg("tol") = 1e-9);
  m.def("is_observable", &is_observable, py::arg("A"), py::arg("C"), py::arg("tol") = 1e-9);
  m.def("is_detectable", &is_detectable, py::arg("A"), py::arg("C"), py::arg("tol") = 1e-9);
  m.def("numerical_rank", &numerical_rank, py::arg("M"), py::arg("tol") = 1e-9);
  m.def("steady_state_rank", &steady_state_rank, py::arg("A"), py::arg("B"), py::arg("C"),
        py::arg("D") = Matrix(), py::arg("tol") = 1e-9, "rank [I - A, -B; C, D].");
  m.def("every_output_reachable", &every_output_reachable, py::arg("A"), py::arg("B"), py::arg("C"),
        py::arg("D") = Matrix(), py::arg("tol") = 1e-9);

  py::class_<LqrResult>(m, "LqrResult", "LQR gain (u = K x), DARE solution P, eig(A + B K).")
      .def_readonly("K", &LqrResult::K)
      .def_readonly("P", &LqrResult::P)
      .def_readonly("closed_loop_eigenvalues", &LqrResult::closed_loop_eigenvalues)
      .def("__iter__", [](const LqrResult& r) {  // K, P = lqr(...)
        return py::iter(py::make_tuple(r.K, r.P));
      });
  m.def("lqr", &lqr, py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"),
        "Infinite-horizon LQR: u = K x with A + B K Schur.");
  m.def("solve_dare", &solve_dare, py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"));
  m.def("dare_residual", &dare_residual, py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"),
        py::arg("P"));
  m.def("solve_discrete_lyapunov", &solve_discrete_lyapunov, py::arg("A"), py::arg("Q"),
        "P with A' P A - P + Q = 0 (A must be Schur).");
  m.def("is_schur", &is_schur, py::arg("A"), py::arg("margin") = 0.0);
  m.def("spectral_radius", &spectral_radius, py::arg("A"));
}

}  // namespace trackmpc::python
