#pragma once
// Condensing: eliminate the states of an OcpQp through the dynamics, leaving a DenseQp in the
// inputs only (Borrelli, Bemporad, Morari, "Predictive Control", ch. 8; theory.md A.4: "the
// condensed form has N·m + n_θ variables").
//
//   x_k = x̄_k + Γ_k z,   z = (u_0, ..., u_{N-1}),   x̄_0 = x0,  x̄_{k+1} = A_k x̄_k + b_k
//
// Γ_k (the prediction matrices) and the Hessian depend only on matrices and are computed once
// at set-up, by column blocks and a backward recursion in O(N²·n²·m); x̄_k, the gradient and the
// constraint bounds depend on x0, q, r, b and the bounds and are refreshed by update() (real-time
// safe). New weights or model data go through update_weights()/update_matrices(), which
// recompute only what depends on them, in place.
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

  /// The update path for new weights (Q, S, R changed; A, B, D, E and the dimensions as at
  /// set-up): recomputes the Hessian only (the prediction matrices and C are kept), writes it into
  /// `dense` (from make_dense()) and refreshes the vectors as update() does. Set-up cost
  /// O(N·n³ + N²·n·m²), no reallocation of `dense`; then call the solver's update_matrices().
  /// Throws DimensionError("ocp", ...) for other dimensions and what OcpQp::validate() throws.
  void update_weights(const OcpQp& ocp, DenseQp& dense);
  /// The update path for new model data (A, B, D, E and/or the weights; same dimensions and the
  /// same bounded state components as at set-up): recomputes the prediction matrices, H and C in
  /// place and refreshes the vectors. As update_weights() otherwise.
  void update_matrices(const OcpQp& ocp, DenseQp& dense);

  /// Real-time safe: recovers the states and the OCP multipliers from a dense solution.
  /// `out` must be sized by out.resize(ocp). The dynamics multipliers follow the Lagrangian
  /// L = J + Σ_k pi_kᵀ(A_k x_k + B_k u_k + b_k − x_{k+1}) + Σ (signed bound multipliers)ᵀ(...).
  void expand(const OcpQp& ocp, const DenseQpSolution& dense_solution, OcpQpSolution& out) noexcept;

  Index nz() const { return nz_; }
  Index n_ineq() const { return n_rows_; }
  /// Offset of u_k in z.
  Index input_offset(Index k) const { return u_offset_[static_cast<std::size_t>(k)]; }
  /// The nonzero leading columns of the prediction matrix Γ_k (x_k = x̄_k + Γ_k z): those of
  /// u_0..u_{k−1}, nx_k x input_offset(k); Γ_k's other columns are zero. Γ_N is nx_N x nz.
  const Matrix& prediction_matrix(Index k) const { return gamma_[static_cast<std::size_t>(k)]; }
  /// The free response x̄_k of the last update()/make_dense().
  const Vector& free_response(Index k) const { return xbar_[static_cast<std::size_t>(k)]; }

 private:
  void setup(const OcpQp& ocp);
  void compute_predictions(const OcpQp& ocp);  // Γ_k by column blocks
  void compute_hessian(const OcpQp& ocp);      // H by the backward recursion
  void compute_rows(const OcpQp& ocp);         // C
  void check_same_layout(const OcpQp& ocp, const DenseQp& dense) const;

  Index nz_ = 0;
  Index n_rows_ = 0;
  std::vector<Index> u_offset_;              // k = 0..N
  std::vector<Matrix> gamma_;                // k = 0..N, nx_k x u_offset_[k] (Γ_k's nonzero part)
  std::vector<Index> g_row_;                 // first C row of stage k's general constraints
  std::vector<Index> x_row_;                 // first C row of stage k's state-bound rows
  std::vector<std::vector<Index>> x_index_;  // bounded state components of stage k
  Matrix H_;
  Matrix C_;
  std::vector<Vector> xbar_;        // free response x̄_k
  std::vector<Vector> adj_;         // adjoint p_k of the gradient recursion / pi in expand
  std::vector<Vector> dx_;          // workspace nx_k
  std::vector<Matrix> cost_to_go_;  // nx_k x nx_k: W_k of compute_hessian() (W_0 unused)
};

}  // namespace trackmpc::qp

namespace trackmpc::qp {

/// Pre-stabilised condensing (Rossiter, Kouvaritakis and Rice, "A numerically robust
/// state-space approach to stable-predictive control strategies", Automatica 34(1), 1998):
/// the inputs are written u_k = K_k x_k + v_k and the QP is condensed in v. Plain condensing
/// predicts with powers of A, so at long horizons of a marginally stable or unstable model the
/// condensed Hessian's condition number grows without bound (1.3e11 on the shared quad_hover_N100,
/// where the dense solver's answers then carry 2.5e-6 of rounding error in u); with the gains of
/// the OcpQp's own unconstrained Riccati recursion,
///
///   P_N = Q_N,  Λ_k = R_k + B_kᵀP_{k+1}B_k,  K_k = −Λ_k⁻¹(S_k + B_kᵀP_{k+1}A_k),
///   P_k = Q_k + A_kᵀP_{k+1}A_k + (S_k + B_kᵀP_{k+1}A_k)ᵀK_k,
///
/// the condensed Hessian is block diagonal, diag(Λ_0, ..., Λ_{N−1}) (completion of squares),
/// and the predictions run on the stable A_k + B_kK_k. The transformed OcpQp is equivalent:
///
///   A'_k = A_k + B_kK_k,  Q'_k = Q_k + K_kᵀS_k + S_kᵀK_k + K_kᵀR_kK_k,  S'_k = S_k + R_kK_k,
///   q'_k = q_k + K_kᵀr_k,  D'_k = D_k + E_kK_k,
///
/// and each input bound becomes a general row K_k(i,:) x_k + v_k(i) ∈ [u_lb_k(i), u_ub_k(i)]
/// (appended after stage k's own rows; v itself is unbounded). Free initial decision variables
/// carried as stage-0 inputs (θ of the MPC for tracking) are transformed like any input.
class Prestabiliser {
 public:
  Prestabiliser() = default;
  /// Set-up (allocates): the gains of `ocp`'s matrices and the transformed OcpQp `out` (its
  /// per-sample data filled from `ocp` too). Throws InvalidArgument("ocp", ...) when a Λ_k is
  /// not positive definite (then the condensed Hessian of `ocp` is not either).
  Prestabiliser(const OcpQp& ocp, OcpQp& out);

  /// Real-time safe: the per-sample data of `out` (x0, b, q, r, the bounds) from `ocp`, which
  /// must have the matrices given at set-up.
  void update(const OcpQp& ocp, OcpQp& out) const noexcept;

  /// Real-time safe: the inputs u in the condensed layout of `layout` (a Condenser of `ocp` or of
  /// the transformed QP: both have the same input offsets) from a solution v of the transformed
  /// QP in the same layout, by the forward recursion u_k = K_k x_k + v_k,
  /// x_{k+1} = A_k x_k + B_k u_k + b_k from x_0 = ocp.x0. `u` must have v's size.
  void recover(const OcpQp& ocp, const Condenser& layout, const VectorCRef& v,
               VectorRef u) const noexcept;

  /// K_k (nu_k x nx_k), k = 0..N−1.
  const Matrix& gain(Index k) const { return K_[static_cast<std::size_t>(k)]; }

 private:
  std::vector<Matrix> K_;
  std::vector<std::vector<Index>> bounded_;  // stage k's inputs with a finite bound
  mutable std::vector<Vector> x_;            // recover()'s states
};

/// Set-up: an estimate of the 2-norm condition number λ_max/λ_min of a symmetric positive
/// definite H, by `iterations` steps each of the power method on H and on H⁻¹ (a Cholesky
/// factorisation; O(iterations·n²) after it). Both iterations approach their eigenvalue from
/// inside, so the estimate is a lower bound (within a small factor of the true value on the
/// shared benchmark QPs). +inf if H is not positive definite.
double condition_estimate(const Matrix& H, int iterations = 30);

}  // namespace trackmpc::qp
