#pragma once
// Shared declarations for the pybind11 bindings; one bind_<layer>() per library layer.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>

#include "trackmpc/core/progress.hpp"
#include "trackmpc/core/types.hpp"

namespace trackmpc::python {
namespace py = pybind11;

/// Thrown out of the library by the set-up reporter of interruptible() when Python has a
/// pending signal (Ctrl-C); turned back into the pending KeyboardInterrupt.
struct SetUpInterrupted {};

/// Runs f() (a controller's or a scenario's set-up) so that Ctrl-C ends it: the library's set-up
/// progress reports (trackmpc/core/progress.hpp: every stage and, at most every 0.1 s, its
/// iterations) take the GIL and let Python run its signal handlers; a raised exception (the
/// KeyboardInterrupt) ends the set-up there. Works with the GIL held or released around f.
template <class F>
auto interruptible(F&& f) -> decltype(f()) {
  try {
    const ProgressScope scope([](const std::string&) {
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) throw SetUpInterrupted{};
    });
    return f();
  } catch (const SetUpInterrupted&) {
    py::gil_scoped_acquire gil;
    throw py::error_already_set();  // the pending KeyboardInterrupt
  }
}

/// A vector argument from any array-like: a number, shape (n,) or (n, 1); otherwise a
/// ValueError naming the argument and the shape (pybind11's own conversion says only "incompatible
/// function arguments", and accepts (n, 1) but not (1, n)).
inline Vector vector_argument(const py::handle& value, const char* name) {
  const auto a = py::array_t<double, py::array::forcecast>::ensure(value);
  if (!a) {
    throw py::value_error(std::string(name) + ": expected a vector of numbers, got " +
                          std::string(py::str(py::type::of(value).attr("__name__"))));
  }
  const bool column = a.ndim() == 2 && a.shape(1) == 1;
  if (a.ndim() > 1 && !column) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) {
      shape += (i ? ", " : "") + std::to_string(a.shape(i));
    }
    throw py::value_error(std::string(name) +
                          ": expected a vector, shape (n,) or (n, 1), got shape " + shape + ")");
  }
  const Index n = a.ndim() == 0 ? 1 : static_cast<Index>(a.shape(0));
  Vector v(n);
  const double* data = a.data();
  const py::ssize_t stride =
      a.ndim() == 0 ? 0 : a.strides(0) / static_cast<py::ssize_t>(sizeof(double));
  for (Index i = 0; i < n; ++i) v(i) = data[i * stride];
  return v;
}

void bind_core(py::module_& m);
void bind_model(py::module_& m);
void bind_sets(py::module_& m);
void bind_qp(py::module_& m);
void bind_mpc(py::module_& m);
void bind_estimation(py::module_& m);
void bind_multicopter(py::module_& m);
void bind_sim(py::module_& m);
void bind_io(py::module_& m);
void bind_campaign(py::module_& m);  // bind_campaign.cpp, called by bind_io
void bind_flight(py::module_& m);
}  // namespace trackmpc::python
