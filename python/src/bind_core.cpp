// Python bindings of core/: version, Status, and the exception hierarchy.
#include "bindings.hpp"
#include "trackmpc/core.hpp"

namespace trackmpc::python {

void bind_core(py::module_& m) {
  m.attr("__version__") = trackmpc::version();
  py::enum_<Status>(m, "Status", "Outcome of a real-time function (never raised).")
      .value("Ok", Status::Ok)
      .value("Optimal", Status::Optimal)
      .value("PrimalInfeasible", Status::PrimalInfeasible)
      .value("DualInfeasible", Status::DualInfeasible)
      .value("MaxIterations", Status::MaxIterations)
      .value("TimeLimit", Status::TimeLimit)
      .value("NumericalFailure", Status::NumericalFailure)
      .value("InvalidInput", Status::InvalidInput)
      .value("NotSetUp", Status::NotSetUp)
      .value("Singular", Status::Singular)
      .value("Working", Status::Working)
      .def_property_readonly("text", [](Status s) { return std::string(to_string(s)); });
  m.def(
      "to_string", [](Status s) { return std::string(to_string(s)); },
      "A short human-readable name of a Status, e.g. 'primal infeasible'.");
  m.def("is_success", &is_success, "True for Status.Ok and Status.Optimal.");

  // Exceptions: trackmpc.Error (a RuntimeError) is the base of all; InvalidArgument is also a
  // ValueError so that generic Python code catches it as one.
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  static PyObject* invalid_type = [&] {
    PyObject* bases = PyTuple_Pack(2, error.ptr(), PyExc_ValueError);
    PyObject* type = PyErr_NewException("trackmpc._trackmpc.InvalidArgument", bases, nullptr);
    Py_DECREF(bases);
    return type;
  }();
  m.attr("InvalidArgument") = py::handle(invalid_type);
  static py::exception<NumericalError> numerical(m, "NumericalError", error.ptr());
  static py::exception<InfeasibleError> infeasible(m, "InfeasibleError", error.ptr());
  static py::exception<ParseError> parse(m, "ParseError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InvalidArgument& e) {
      PyErr_SetString(invalid_type, e.what());
    } catch (const NumericalError& e) {
      numerical(e.what());
    } catch (const InfeasibleError& e) {
      infeasible(e.what());
    } catch (const ParseError& e) {
      parse(e.what());
    } catch (const Error& e) {
      error(e.what());
    }
  });
}

}  // namespace trackmpc::python
