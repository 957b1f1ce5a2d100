#pragma once
// Python bindings of the multicopter trajectory part (flatness, piecewise polynomials, waypoint
// solves, time allocation and scaling, polynomial collision checks). Called from
// bind_multicopter() after Vehicle is bound.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

namespace trackmpc::python {
void bind_multicopter_poly(pybind11::module_& m);
/// Time-optimal jerk-limited rest-to-rest motion (bind_jerk_limited.cpp).
void bind_jerk_limited(pybind11::module_& m);

/// The dict {"position", "velocity", "acceleration", "jerk"} of len(t) x 3 arrays, row i filled by
/// eval(i, t[i], p, v, a, j) (which may throw to report a bad sample).
template <class Eval>
pybind11::dict sample_kinematics(const Eigen::VectorXd& t, Eval&& eval) {
  Eigen::MatrixXd P(t.size(), 3), V(t.size(), 3), A(t.size(), 3), J(t.size(), 3);
  Eigen::Vector3d p, v, a, j;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    eval(i, t[i], p, v, a, j);
    P.row(i) = p.transpose();
    V.row(i) = v.transpose();
    A.row(i) = a.transpose();
    J.row(i) = j.transpose();
  }
  pybind11::dict d;
  d["position"] = P;
  d["velocity"] = V;
  d["acceleration"] = A;
  d["jerk"] = J;
  return d;
}

}  // namespace trackmpc::python
