#pragma once
// Condensing: eliminate the states of an OcpQp through the dynamics, leaving a DenseQp in the
// inputs only (Borrelli, Bemporad, Morari, "Predictive Control", ch. 8; theory.md A.4: "the
// condensed form has N·m + n_θ variables").
//
//   x_k = x̄_k + Γ_k z,   z = (u_0, ..., u_{N-1}),   x̄_0 = x0,  x̄_{k+1} = A_k x̄_k + b_k
//
// Γ_k (the prediction matrices) and the Hessian depend only on matrices and are computed once
// at set-up; x̄_k, the gradient and the constraint bounds depend on x0, q, r, b and the bounds
// and are refreshed by update() (real-time safe).
#include <vector>

#include "trackmpc/core/types.hpp"
#include "trackmpc/qp/problem.hpp"

namespace trackmpc::qp {

/// Condensing of an OcpQp into a DenseQp over z = (u_0, ..., u_{N-1}).
///
/// Layout of the DenseQp it produces (n_eq = 0, everything two-sided goes to C):
///   - z_lb/z_ub: the input bounds u_lb_k/u_ub_k;
///   - C rows, in stage order k = 0..N: first the general constraints D_k x_k + E_k u_k of stage
///     k (equal bounds mean an equality, the dense solvers treat such rows as equalities), then
///     (for k >= 1) one row per state component that has a finite bound at set-up.
/// The set of bounded state components is fixed at set-up: a state bound that is infinite on
/// both sides when the Condenser is constructed stays unconstrained (update() ignores it).
class Condenser {
 public:
  Condenser() = default;
  /// Validates `ocp`, precomputes Γ_k and H, and sizes `dense` (allocates). Throws
  /// InvalidArgument/DimensionError for an invalid OcpQp.
  explicit Condenser(const OcpQp& ocp);
  /// Same as the constructor, also filling `dense` completely (matrices and vectors).
  Condenser(const OcpQp& ocp, DenseQp& dense);

  /// Allocates `dense` with the right dimensions and fills it completely.
  void make_dense(const OcpQp& ocp, DenseQp& dense);

  /// Real-time safe: refreshes the data of `dense` that depends on per-sample data of `ocp`
  /// (x0, q, r, b, the input/state/general bounds); H and C are left untouched. `ocp` must have
  /// the matrices and dimensions given at set-up and `dense` must come from make_dense().
  void update(const OcpQp& ocp, DenseQp& dense) noexcept;

  /// Real-time safe: recovers the states and the OCP multipliers from a dense solution.
  /// `out` must be sized by out.resize(ocp). The dynamics multipliers follow the Lagrangian
  /// L = J + Σ_k pi_kᵀ(A_k x_k + B_k u_k + b_k − x_{k+1}) + Σ (signed bound multipliers)ᵀ(...).
  void expand(const OcpQp& ocp, const DenseQpSolution& dense_solution, OcpQpSolution& out) noexcept;

  Index nz() const { return nz_; }
  Index n_ineq() const { return n_rows_; }
  /// Offset of u_k in z.
  Index input_offset(Index k) const { return u_offset_[static_cast<std::size_t>(k)]; }
  /// Prediction matrix Γ_k (nx_k x nz): x_k = x̄_k + Γ_k z.
  const Matrix& prediction_matrix(Index k) const { return gamma_[static_cast<std::size_t>(k)]; }
  /// The free response x̄_k of the last update()/make_dense().
  const Vector& free_response(Index k) const { return xbar_[static_cast<std::size_t>(k)]; }

 private:
  void setup(const OcpQp& ocp);

  Index nz_ = 0;
  Index n_rows_ = 0;
  std::vector<Index> u_offset_;              // k = 0..N
  std::vector<Matrix> gamma_;                // k = 0..N, nx_k x nz
  std::vector<Index> g_row_;                 // first C row of stage k's general constraints
  std::vector<Index> x_row_;                 // first C row of stage k's state-bound rows
  std::vector<std::vector<Index>> x_index_;  // bounded state components of stage k
  Matrix H_;
  Matrix C_;
  std::vector<Vector> xbar_;  // free response x̄_k
  std::vector<Vector> adj_;   // adjoint p_k of the gradient recursion / pi in expand
  std::vector<Vector> dx_;    // workspace nx_k
};

}  // namespace trackmpc::qp
