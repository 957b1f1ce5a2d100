#pragma once
// Python bindings of the multicopter trajectory part (flatness, piecewise polynomials, waypoint
// solves, time allocation and scaling, polynomial collision checks). Called from
// bind_multicopter() after Vehicle is bound.
#include <pybind11/pybind11.h>

namespace trackmpc::python {
void bind_multicopter_poly(pybind11::module_& m);
/// Time-optimal jerk-limited rest-to-rest motion (bind_jerk_limited.cpp).
void bind_jerk_limited(pybind11::module_& m);
}  // namespace trackmpc::python
