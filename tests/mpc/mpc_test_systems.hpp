#pragma once
// Test systems shared by the mpc tests: the seed's double integrator (|x|∞ <= 5, |u|∞ <= 0.3)
// and seeded random stabilisable systems (n <= 4, m <= 2, p <= m, random boxes).
#include <Eigen/Eigenvalues>
#include <initializer_list>
#include <random>

#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/model/structure.hpp"
#include "trackmpc/mpc/constraints.hpp"

namespace trackmpc::test {

inline model::LinearModel double_integrator() {
  Matrix A(2, 2), B(2, 2), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0, 0.5, 1, 0.5;
  C << 1, 0;
  return model::LinearModel(A, B, C);
}

inline mpc::Constraints seed_constraints() {
  return mpc::Constraints::symmetric_box(2, 5.0, 2, 0.3);
}

inline Vector vec(std::initializer_list<double> v) {
  Vector out(static_cast<Index>(v.size()));
  Index i = 0;
  for (double x : v) out(i++) = x;
  return out;
}

inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

struct RandomCase {
  model::LinearModel model;
  mpc::Constraints Z;
};

/// Stabilisable (A, B) with at least one steady state besides 0, C of full row rank p <= m, A
/// scaled to a spectral radius in [0.5, 1.2] (some open-loop unstable plants), random boxes.
inline RandomCase random_case(std::mt19937_64& rng) {
  for (;;) {
    const Index n = static_cast<Index>(std::uniform_int_distribution<int>(2, 4)(rng));
    const Index m = static_cast<Index>(std::uniform_int_distribution<int>(1, 2)(rng));
    const Index p =
        static_cast<Index>(std::uniform_int_distribution<int>(1, static_cast<int>(m))(rng));
    Matrix A(n, n), B(n, m), C(p, n);
    for (Index i = 0; i < A.size(); ++i) A.data()[i] = uniform(rng, -1.0, 1.0);
    for (Index i = 0; i < B.size(); ++i) B.data()[i] = uniform(rng, -1.0, 1.0);
    for (Index i = 0; i < C.size(); ++i) C.data()[i] = uniform(rng, -1.0, 1.0);
    const double rho = A.eigenvalues().cwiseAbs().maxCoeff();
    if (rho < 1e-3) continue;
    A *= uniform(rng, 0.5, 1.2) / rho;
    if (!model::is_stabilizable(A, B)) continue;
    model::LinearModel mdl(A, B, C);
    Vector xl(n), xu(n), ul(m), uu(m);
    for (Index i = 0; i < n; ++i) {
      xl(i) = -uniform(rng, 2.0, 6.0);
      xu(i) = uniform(rng, 2.0, 6.0);
    }
    for (Index i = 0; i < m; ++i) {
      ul(i) = -uniform(rng, 0.5, 2.0);
      uu(i) = uniform(rng, 0.5, 2.0);
    }
    return {mdl, mpc::Constraints::box(xl, xu, ul, uu)};
  }
}

}  // namespace trackmpc::test
