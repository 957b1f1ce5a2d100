#pragma once
// Discrete-time LTI models x+ = A x + B u, y = C x + D u, and zero-order-hold discretisation.
// Everything here is set-up code: it allocates and throws trackmpc exceptions on misuse.
#include <utility>

#include "trackmpc/core/types.hpp"

namespace trackmpc::model {

/// A discrete-time linear time-invariant model (the seed's prediction model, eq. (1)):
///     x(k+1) = A x(k) + B u(k),   y(k) = C x(k) + D u(k),
/// with n states, m inputs and p outputs. Immutable after construction.
class LinearModel {
 public:
  /// Validates shapes and finiteness. An empty D (the default) means D = 0 (p x m).
  /// `sample_time` (seconds) is carried along for simulation and plotting and must be > 0.
  /// Throws DimensionError / InvalidArgument naming the offending matrix, e.g.
  /// "B: expected a 2xm matrix with 2 rows, got 3x1".
  LinearModel(Matrix A, Matrix B, Matrix C, Matrix D = Matrix(), double sample_time = 1.0);

  /// The zero-order-hold discretisation of dx/dt = Ac x + Bc u, y = C x + D u with period
  /// `sample_time` (seconds). C and D are unchanged by a ZOH; an empty D means zeros.
  static LinearModel from_continuous(const Matrix& Ac, const Matrix& Bc, const Matrix& C,
                                     const Matrix& D, double sample_time);

  const Matrix& A() const noexcept { return A_; }
  const Matrix& B() const noexcept { return B_; }
  const Matrix& C() const noexcept { return C_; }
  const Matrix& D() const noexcept { return D_; }
  Index n() const noexcept { return A_.rows(); }                ///< number of states
  Index m() const noexcept { return B_.cols(); }                ///< number of inputs
  Index p() const noexcept { return C_.rows(); }                ///< number of outputs
  double sample_time() const noexcept { return sample_time_; }  ///< seconds

 private:
  Matrix A_, B_, C_, D_;
  double sample_time_;
};

/// Zero-order-hold discretisation: returns (A, B) = (e^{Ac dt}, ∫_0^dt e^{Ac s} ds Bc), read off
/// the exponential of the augmented matrix [[Ac, Bc], [0, 0]]·dt (Van Loan's block trick; works
/// for singular Ac, e.g. integrators). dt in seconds, > 0.
std::pair<Matrix, Matrix> discretize_zoh(const Matrix& Ac, const Matrix& Bc, double dt);

}  // namespace trackmpc::model
