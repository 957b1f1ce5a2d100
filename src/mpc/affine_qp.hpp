#pragma once
// Private: a dense QP whose matrices are fixed at set-up and whose vectors are affine maps of a
// per-sample parameter p (the periodic and harmonic MPC for tracking build theirs directly,
// not as an OcpQp):
//
//   min ½zᵀHz + (G_p p)ᵀz   s.t.  A_eq z = B_eq p,  c_lb0 − C_p p <= C_z z <= c_ub0 − C_p p,
//                                 z_lb <= z <= z_ub
//
// solved by the hot-started qp::DenseActiveSetSolver. load(p) costs three matrix–vector
// products and never allocates.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "mpc/common.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/problem.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc::detail {

/// An affine expression v = Z z + P p of the QP's variables z and the parameter p.
struct Affine {
  Matrix Z, P;
};

class AffineQp {
 public:
  /// nz variables, np parameters, n_eq equality rows, nc inequality rows (all zero, rows
  /// unbounded, variables free).
  void allocate(Index nz, Index np, Index n_eq, Index nc);
  /// ‖E_z z + E_p p‖²_W: adds 2E_zᵀWE_z to H and 2E_zᵀWE_p to G_p.
  void add_cost(const Matrix& Ez, const Matrix& Ep, const Matrix& W);
  /// Rows lo − M_p p <= M_z z <= hi − M_p p from `row` on.
  void set_rows(Index row, const Matrix& Mz, const Matrix& Mp, const Vector& lo, const Vector& hi);
  /// Equality rows M_z z + M_p p = 0 from `row` on.
  void set_equalities(Index row, const Matrix& Mz, const Matrix& Mp);
  /// Makes H positive definite without changing the minimiser where possible: the exact penalty
  /// ρ‖A_eq z − B_eq p‖² (zero on the feasible set; ρ = max(1, max H_ii)/‖A_eq‖₂²), then, only
  /// if H is still singular (the QP is not strictly convex):
  ///   null_space_weight = 0: reg·‖z‖², reg = max(min_reg, 1e-12·λ_max(H));
  ///   null_space_weight > 0: reg·‖V_0ᵀz‖² on H's null space V_0 (eigenvalues <= 1e-9·λ_max),
  ///     reg = max(min_reg, null_space_weight·λ_max(H)): better conditioned, exact elsewhere.
  /// Returns reg (0 if not needed).
  double condition(double min_reg, double null_space_weight = 0.0);
  /// reg·‖V_0ᵀz‖², the regularisation's share of the objective at z. Real-time safe.
  double regularisation_cost(const Vector& z) noexcept;
  /// Eliminates the equalities A_eq z = B_eq p (after condition(), before setup()): the
  /// variables are split into free ones ζ and n_eq eliminated ones z_e, chosen greedily in
  /// `order` (full-variable indices, preferred first) as the first columns of A_eq that are
  /// linearly independent of those chosen before (relative residual > 1e-6), and
  ///   z = E ζ + F p,  z_e = −A_e⁻¹A_f ζ + A_e⁻¹B_eq p
  /// is substituted: H ← EᵀHE, G_p ← Eᵀ(HF + G_p), C_z ← C_zE, C_p ← C_p + C_zF; the bounds of
  /// each eliminated variable (if any is finite) become a general row appended after the
  /// others. The objective on the feasible set and the feasible set itself are those of the
  /// original QP (the exact penalty of condition() vanishes on it), so the minimiser is the
  /// same. Returns false and leaves the QP as it is if A_eq does not have full row rank.
  bool eliminate_equalities(const std::vector<Index>& order);
  /// The number of variables before eliminate_equalities() (the size of expand()'s z).
  Index full_size() const noexcept { return n_full_; }
  /// Real-time safe: the full z = E ζ + F p of the solver's solution ζ at parameter p.
  const Vector& expand(const Vector& p) noexcept;
  /// The signed multiplier of the bounds of full variable i in a solution of this QP: its bound
  /// row's, or the general row's that replaced it (0 if it has no finite bound).
  double bound_multiplier(const qp::DenseQpSolution& s, Index i) const noexcept;
  /// Sets that multiplier in `s` (no effect if variable i has no finite bound).
  void set_bound_multiplier(qp::DenseQpSolution& s, Index i, double y) const noexcept;
  /// Builds the DenseQp and the solver (allocates; throws what the solver throws). With
  /// scale_objective, H and G_p are first multiplied by the power of two σ nearest to
  /// 1/max H_ii (objective_scale; the minimiser is the same, the multipliers are σ times the
  /// unscaled ones): the solver's refinement trigger and tolerances are absolute, and on the
  /// periodic MPC's QPs (max H_ii ~ 1e4–1e5 from S = 100·I over T samples) the rounding-level
  /// dual residual of the unscaled QP set off its iterative refinement on most samples.
  void setup(const qp::QpSettings& settings, bool scale_objective = false);
  /// Real-time safe: the vectors of the DenseQp for p.
  void load(const Vector& p) noexcept;
  /// The (x, z) for which the QP's rows, equalities and variable bounds hold, with the parameter
  /// p = (x, rest) (x its first nx entries, `rest` the others held fixed), as a polyhedron in
  /// v = (x, z); the box x_min <= x <= x_max is added (the controllers check x(0) before the
  /// QP). Rows with an infinite bound are left out. Projected onto x it is the controller's
  /// feasible set (its domain of attraction). Set-up code (allocates).
  sets::Polyhedron lifted_feasible_set(Index nx, const Vector& rest, const Vector& x_min,
                                       const Vector& x_max) const;

  Matrix H, Gp, Cz, Cp, Aeq, Beq;
  Vector c_lb0, c_ub0, z_lb, z_ub;
  qp::DenseQp dense;
  std::unique_ptr<qp::DenseActiveSetSolver> solver;
  double rho = 0.0, reg = 0.0;
  double objective_scale = 1.0;  ///< σ of setup(); 1 if not scaled
  Matrix V0;  ///< the regularised null directions of H (null-space variant; else 0 columns)

 private:
  Vector c_tmp_, v0_tmp_;
  // eliminate_equalities(): where full variable i went, pos_[i] = its index in ζ (>= 0) or
  // −1 − k for the k-th eliminated variable, whose bounds are general row elim_row_[k] (−1:
  // none); rows Ee_, Fe_ give z_e = Ee_ ζ + Fe_ p.
  Index n_full_ = 0;
  std::vector<Index> pos_, elim_, elim_row_;
  Matrix Ee_, Fe_;
  Vector z_full_, ze_tmp_;
  // setup(): the nonzero columns of C_p (indices and values) and p's entries there.
  std::vector<Index> cp_cols_;
  Matrix Cp_used_;
  Vector p_used_;
};

/// The feasible (x, z) of the periodic or harmonic controller's QP at d̂ (empty: 0): its rows do
/// not depend on the reference, which is held at 0. DimensionError naming d_hat.
sets::Polyhedron artificial_feasible_set(const AffineQp& qp, Index n, Index nd, const Vector& d_hat,
                                         const Constraints& Z);
/// InvalidArgument "(i, j)" unless i != j are state indices in [0, n).
void check_state_pair(Index i, Index j, Index n);

/// The checks and defaults shared by the periodic and harmonic MPC's settings (fields horizon,
/// period, Q, R, S, K, lambda, regularisation, tol_state): Z valid, N >= 1, λ ∈ (0, 1),
/// T >= min_period, Q = R = I and K = LQR when empty, S = 100·I when empty, all SPD; the
/// disturbance model's shapes. Errors name the argument ("settings.period", ...). Set-up code.
template <class Settings>
void check_artificial_settings(const model::LinearModel& model, const Constraints& Z,
                               Settings& settings, const estimation::DisturbanceModel& dist,
                               Index min_period) {
  const Index n = model.n(), m = model.m(), p = model.p(), nd = dist.nd();
  Z.validate(n, m);
  check_horizon_lambda(settings.horizon, settings.lambda);
  if (settings.period < min_period) {
    throw InvalidArgument("settings.period",
                          "expected the reference's period T >= " + std::to_string(min_period) +
                              " (samples), got " + std::to_string(settings.period));
  }
  Matrix P_unused;
  resolve_lqr_weights(model, settings.Q, settings.R, settings.K, P_unused);
  if (settings.S.size() == 0) settings.S = 100.0 * Matrix::Identity(p, p);
  check_weight(settings.S, p, "settings.S");
  if (!(settings.regularisation >= 0.0) || !std::isfinite(settings.regularisation)) {
    throw InvalidArgument("settings.regularisation", "expected a finite value >= 0");
  }
  if (!(settings.tol_state >= 0.0)) {
    throw InvalidArgument("settings.tol_state", "expected a value >= 0");
  }
  if (nd > 0 || dist.Dd.size() > 0) {
    check_shape(dist.Bd, n, nd, "disturbance.Bd");
    check_shape(dist.Dd, p, nd, "disturbance.Dd");
    check_finite(dist.Bd, "disturbance.Bd");
    check_finite(dist.Dd, "disturbance.Dd");
  }
}

}  // namespace trackmpc::mpc::detail
