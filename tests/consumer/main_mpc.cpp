// Built against the installed package, linking only trackmpc::mpc: the control core without
// io (no yaml-cpp, no JSON). run_consumer.cmake checks that libtrackmpc_io is not loaded.
#include <trackmpc/mpc.hpp>
#include <trackmpc/sets.hpp>

#include <cmath>
#include <iostream>

int main() {
  using trackmpc::Matrix;
  using trackmpc::Vector;
  // A double integrator: every output value is a steady state, n_θ = m = 1.
  Matrix A(2, 2);
  A << 1.0, 1.0, 0.0, 1.0;
  Matrix B(2, 1);
  B << 0.5, 1.0;
  Matrix C(1, 2);
  C << 1.0, 0.0;
  const trackmpc::model::LinearModel model(A, B, C);
  const trackmpc::mpc::SteadyStateParametrisation ss(model);
  // One LP through the Clp-backed solver of sets: the largest ball in a box.
  const trackmpc::sets::Polyhedron box =
      trackmpc::sets::Polyhedron::box(Vector::Constant(2, -1.0), Vector::Constant(2, 2.0));
  const double radius = box.chebyshev_center().radius;
  std::cout << "trackmpc::mpc n_theta " << ss.n_theta() << ", Chebyshev radius " << radius << "\n";
  return ss.n_theta() == 1 && ss.every_output_reachable() && std::abs(radius - 1.5) < 1e-9 ? 0 : 1;
}
