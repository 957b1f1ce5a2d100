#pragma once
// MPC for tracking periodic references: Limon, Pereira, Muñoz de la Peña, Alamo, Jones &
// Zeilinger, "MPC for tracking periodic references", IEEE TAC 61(4) (2016) 1123–1128, with the
// terminal equality of their Section IV (see also Krupa, Limon & Alamo, "Recent advancements on
// MPC for tracking: periodic and harmonic formulations", arXiv 2406.16496). For a T-periodic
// reference r (one period r(k), ..., r(k+T−1) read from the window passed to control()), the
// decision variables are u(0..N−1) and an artificial T-periodic trajectory (x_r(j), u_r(j)),
// j = 0..T−1, of the prediction model:
//
//   min  Σ_{j<N} ‖x(j) − x_r(j)‖²_Q + ‖u(j) − u_r(j)‖²_R  +  V_p(x_r, u_r; r)          (P1a)
//   V_p = Σ_{j=0}^{T−1} ‖C x_r(j) + D u_r(j) (+ D_d d̂) − r(k+j)‖²_S                   (P1b)
//   s.t. x(0) = x,  x(j+1) = A x(j) + B u(j) (+ B_d d̂),  (x(j), u(j)) ∈ Z, j < N         (P1c)
//        x_r(j+1) = A x_r(j) + B u_r(j) (+ B_d d̂),  x_r(T) = x_r(0)                      (P1d)
//        (x_r(j), u_r(j)) ∈ λZ, j = 0..T−1                                                 (P1e)
//        x(N) = x_r(N mod T)                                                               (P1f)
//
// (indices of x_r, u_r taken mod T). The variables are z = (u(0..N−1), x_r(0), u_r(0..T−1)):
// N·m + n + T·m. The states x(j) and x_r(j) are eliminated by the dynamics. The periodicity
// (P1d) and the terminal equality (P1f), 2n linear equalities in (z, p), are substituted out
// (settings.eliminate_equalities): 2n of the last inputs (u(N−1), ... for (P1f), u_r(T−1), ...
// for (P1d)) become affine functions of the others and of p, whose bounds become general rows,
// so the QP has N·m + n + T·m − 2n variables and no equality; its minimiser is the same.
// Hessian and constraint matrices are fixed at set-up; per sample only the vectors change, each
// an affine map of p = (x, r(k..k+T−1), d̂) read off at set-up (one matrix–vector product per
// vector).
//
// Recursive feasibility holds for any reference (and any change of it): the shifted plan,
// completed with u(N) = u_r(N mod T), and the artificial trajectory shifted by one sample are
// feasible at the next sample (Limon et al. 2016, recursive feasibility with the equality
// terminal). Under a fixed periodic reference the closed loop converges to the admissible
// periodic trajectory minimising V_p (their asymptotic stability result); the tests measure both.
//
// A change of the period T requires a new controller: T fixes the QP's dimensions.
#include <memory>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/controller.hpp"
#include "trackmpc/qp/problem.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc {

struct PeriodicMpcSettings {
  Index horizon = 5;  ///< N >= 1
  Index period = 0;   ///< T >= 1, the reference's period in samples (required)
  Matrix Q;           ///< n x n SPD; empty = identity
  Matrix R;           ///< m x m SPD; empty = identity
  Matrix S;           ///< p x p SPD weight of the offset cost V_p (P1b); empty = 100·I
  Matrix K;  ///< gain of the TerminalLaw fallback u = K(x − x_r) + u_r; empty = LQR(Q, R)
  double lambda = 0.99;  ///< the artificial trajectory lies in λZ (P1e), λ ∈ (0, 1)
  /// Before each solve the dual active-set solver's working set is the previous one shifted by
  /// one sample (rows of x(j), u(j) → j−1, rows of x_r(j), u_r(j) → j−1 mod T), the working
  /// set of the shifted candidate; false: the previous working set unchanged.
  bool shift_warm_start = true;
  /// Substitute the periodicity and terminal equalities out of the QP (2n fewer variables, no
  /// equality rows, the same minimiser; if they are linearly dependent they are kept) and scale
  /// the QP's objective by a power of two to max H_ii ≈ 1 (the same minimiser; see
  /// detail::AffineQp::setup). false: the QP as before both (2n equality rows, unscaled), for
  /// comparison.
  bool eliminate_equalities = true;
  /// The Hessian carries the exact penalty ρ‖A_eq z − b_eq‖² of the equalities (zero on the
  /// feasible set: the minimiser is unchanged). If it is still singular, i.e. the QP is not
  /// strictly convex (trajectories with the same outputs and costs, e.g. the seed's two-input
  /// double integrator with y = x1), reg·‖z‖² is added at set-up, reg = max(this,
  /// 1e-9·λ_max(H)); the reported cost includes it.
  double regularisation = 1e-10;
  qp::QpSettings qp;
  double tol_state = 1e-9;  ///< x(0) outside the state box by more than this: PrimalInfeasible
};

/// The core's (x_s, u_s, y_s) is (x_r(0), u_r(0), y_r(0)): the artificial trajectory at the
/// current sample.
struct PeriodicMpcResult : ControlResult {
  Matrix x_r;                ///< n x T artificial trajectory, column j = x_r(j) (pairs r(k+j))
  Matrix u_r;                ///< m x T
  Matrix y_r;                ///< p x T, C x_r + D u_r (+ D_d d̂)
  double offset_cost = 0.0;  ///< V_p at the optimum (cost includes it)
};

class PeriodicMpcForTracking final : public Controller {
 public:
  /// Allocates: the QP (matrices and the affine maps of its vectors) and the solver. Throws
  /// InvalidArgument/DimensionError naming the argument (settings.period, settings.horizon,
  /// settings.Q/R/S/K, settings.lambda, constraints.*, disturbance.*) for invalid data.
  PeriodicMpcForTracking(const model::LinearModel& model, const Constraints& constraints,
                         const PeriodicMpcSettings& settings,
                         const estimation::DisturbanceModel& disturbance = {});
  ~PeriodicMpcForTracking() override;
  PeriodicMpcForTracking(PeriodicMpcForTracking&&) noexcept;
  PeriodicMpcForTracking& operator=(PeriodicMpcForTracking&&) noexcept;

  const char* name() const noexcept override { return "periodic_mpc_for_tracking"; }
  Index nx() const noexcept override;
  Index nu() const noexcept override;
  Index ny() const noexcept override;
  Index nd() const noexcept override;
  /// T − 1: control() reads r(k), ..., r(k+T−1).
  Index preview() const noexcept override;

  /// Real-time safe (noexcept, no allocation): one QP. r: p x (>= T), column j = r(k+j)
  /// (columns beyond T are ignored); d_hat: size n_d or empty (d̂ = 0). Wrong sizes or
  /// non-finite data: InvalidInput and the fallback (shifted plan, then the terminal law
  /// u = K(x − x_r) + u_r about the shifted artificial trajectory, clipped to the input box).
  const PeriodicMpcResult& control(const VectorCRef& x, const MatrixCRef& r,
                                   const VectorCRef& d_hat) noexcept override;
  const PeriodicMpcResult& control(const VectorCRef& x, const MatrixCRef& r) noexcept {
    return control(x, r, no_disturbance());
  }
  const PeriodicMpcResult& result() const noexcept override;
  /// Forgets the plan, the artificial trajectory and the warm start. Real-time safe.
  void reset() noexcept override;

  // ---- set-up-time analysis (allocating) ----
  /// The feasible (x, z) of the QP, z its variables: a polyhedron that does not depend on the
  /// reference (the reference enters the cost only), at d̂ (empty: 0).
  sets::Polyhedron feasible_set_lifted(const Vector& d_hat = Vector()) const;
  /// The feasible set, i.e. the domain of attraction, projected onto (x_i, x_j).
  sets::Polygon feasible_set(Index i = 0, Index j = 1, const Vector& d_hat = Vector()) const;

  Index horizon() const noexcept;
  Index period() const noexcept;
  const PeriodicMpcSettings& settings() const noexcept;  ///< with the defaults resolved
  /// Dimensions of the QP solved: N·m + n + T·m − 2n variables and no equalities (with
  /// settings.eliminate_equalities; else N·m + n + T·m and 2n), inequality rows (those of the
  /// eliminated variables' bounds included).
  Index qp_variables() const noexcept;
  Index qp_equalities() const noexcept;
  Index qp_constraints() const noexcept;
  /// The regularisation added to H at set-up (0 if none was needed).
  double regularisation() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackmpc::mpc
