#pragma once
// The standard tracking MPC of the seed's eq. (6): a regulator towards the setpoint (x_r, u_r)
// that the target calculator (5) returns for the reference r, with a terminal cost and a
// terminal constraint x(N) ∈ X_f(r).
//
// What is computed when (the real-time contract):
//   * construction (allocates, may throw): the steady-state parametrisation, the target QP, the
//     LQR gain K and cost P, for TerminalKind::InvariantSet the invariant set for tracking
//     Γ = O^w_{∞,λ} on (x, θ[, d]) (one Gilbert–Tan run), the OcpQp, its condensation and the
//     dense active-set solver's factorisations.
//   * control(x, r) (real-time safe: noexcept, no allocation): the target (x_r, u_r) = θ_r for r
//     (a small QP), the terminal set X_f(r) = {x : F_x x <= g − F_θ θ_r} — the slice of Γ at
//     θ_r, which equals x_r ⊕ O_∞(r) exactly, where O_∞(r) is the maximal invariant set of
//     e⁺ = (A+BK)e under (e + x_r, Ke + u_r) ∈ Z (theory.md A.2, B.4; because the steady state
//     lies in λZ the extra row M_θθ ∈ λZ of Γ is inactive) — so the set follows the setpoint
//     with the constraints taken around that setpoint, at the cost of one matrix-vector
//     product; the linear cost terms; the condensed QP's vectors; one hot-started solve.
//   * standard_terminal_set() in terminal.hpp computes X_f(r) directly in error coordinates
//     (allocating); the tests check that both agree.
#include <memory>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/steady_state.hpp"
#include "trackmpc/mpc/target.hpp"
#include "trackmpc/mpc/terminal.hpp"
#include "trackmpc/qp/problem.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc {

/// Terminal ingredients of eq. (6d).
enum class TerminalKind : std::uint8_t {
  InvariantSet,  ///< V_f = ‖x(N) − x_r‖²_P and x(N) ∈ X_f(r) = x_r ⊕ O_∞(r) (LQR terminal law)
  Equality,  ///< V_f = 0 and x(N) = x_r (the seed's "particular case")
  None,      ///< V_f = ‖x(N) − x_r‖²_P, no terminal constraint (no stability guarantee)
};
const char* to_string(TerminalKind kind) noexcept;

/// What control() applied when the QP could not be solved.
enum class Fallback : std::uint8_t {
  None,         ///< the optimal u*(0) was applied
  ShiftedPlan,  ///< the previous optimal plan, shifted by the steps since it was computed
  TerminalLaw,  ///< u = K(x − x_r) + u_r clipped to the input box (no plan left)
  SteadyInput,  ///< u = u_r clipped to the input box (the state itself was invalid)
};
const char* to_string(Fallback fallback) noexcept;

struct TrackingMpcSettings {
  Index horizon = 3;  ///< N >= 1
  Matrix Q;           ///< n x n, symmetric positive definite; empty = identity
  Matrix R;           ///< m x m, symmetric positive definite; empty = identity
  Matrix K;           ///< m x n terminal gain (u = Kx); empty = LQR(Q, R)
  Matrix P;           ///< n x n terminal cost; empty = the LQR Riccati solution
  TerminalKind terminal = TerminalKind::InvariantSet;
  double lambda = 0.99;          ///< Z_s = λZ for the target (and the slice of Γ), λ ∈ (0, 1)
  TargetSettings target;         ///< target calculator; its lambda/use_custom_set are overridden
  qp::QpSettings qp;             ///< dense active-set solver settings
  qp::Backend backend{};         ///< QP solver (set-up), default DenseActiveSet; docs/qp.md
  int max_set_iterations = 200;  ///< Gilbert–Tan cap (set-up)
  double tol_state = 1e-9;       ///< x(0) ∈ X is checked with this tolerance
};

/// Output of control(); sized at construction and overwritten by every call.
struct TrackingMpcResult {
  Status status = Status::NotSetUp;  ///< QP status (Optimal, PrimalInfeasible, InvalidInput...)
  Fallback fallback = Fallback::None;
  Vector u;                        ///< the input to apply (u*(0), or the fallback's)
  Vector x_r, u_r;                 ///< the setpoint used
  bool target_admissible = false;  ///< r itself is reachable in Z_s
  Matrix x_pred;                   ///< n x (N+1) predicted states (last optimal plan on fallback)
  Matrix u_pred;                   ///< m x N predicted inputs (last optimal plan on fallback)
  int plan_age = 0;                ///< steps since x_pred/u_pred were computed (0 when optimal)
  double cost = 0.0;               ///< V_N of (6) at the optimum, without ½
  double solve_time_us = 0.0;      ///< whole control() call, µs
  int qp_iterations = 0;
};

class TrackingMpc {
 public:
  /// Allocates and validates everything (throws InvalidArgument naming the argument: N = 0,
  /// weights not positive definite, empty constraint set, ...; NumericalError if O_∞ is not
  /// finitely determined).
  TrackingMpc(const model::LinearModel& model, const Constraints& constraints,
              const TrackingMpcSettings& settings = {},
              const estimation::DisturbanceModel& disturbance = {});
  ~TrackingMpc();
  TrackingMpc(TrackingMpc&&) noexcept;
  TrackingMpc& operator=(TrackingMpc&&) noexcept;

  /// Real-time safe. r of size p; a wrong size or NaN gives status InvalidInput and a fallback.
  const TrackingMpcResult& control(const VectorCRef& x, const VectorCRef& r) noexcept;
  /// With the disturbance-corrected model (11): target and predictions use B_d d̂ and D_d d̂.
  const TrackingMpcResult& control(const VectorCRef& x, const VectorCRef& r,
                                   const VectorCRef& d_hat) noexcept;
  const TrackingMpcResult& result() const noexcept;
  /// Forget the stored plan (fallback) and the solver's warm start. Real-time safe.
  void reset() noexcept;

  // ---- set-up-time analysis (allocating) ----
  /// X_f(r) in x coordinates (the slice of Γ at θ_r, irredundant). InvariantSet only.
  sets::Polyhedron terminal_set(const Vector& r, const Vector& d_hat = Vector()) const;
  /// The feasible (x, u(0), ..., u(N−1)) of (6) as a polyhedron in R^{n + N m}.
  sets::Polyhedron feasible_set_lifted(const Vector& r, const Vector& d_hat = Vector()) const;
  /// X_N(r) projected exactly onto the coordinates (x_i, x_j) (for n = 2: X_N(r) itself).
  sets::Polygon feasible_set(const Vector& r, Index i = 0, Index j = 1,
                             const Vector& d_hat = Vector()) const;
  /// x ∈ X_N(r) (one LP).
  bool is_feasible(const Vector& x, const Vector& r, const Vector& d_hat = Vector()) const;

  Index horizon() const noexcept;
  const Matrix& K() const noexcept;
  const Matrix& P() const noexcept;
  const TrackingMpcSettings& settings() const noexcept;
  SteadyStateTarget& target() noexcept;
  /// Γ (InvariantSet only; throws InvalidArgument otherwise).
  const InvariantSetForTracking& invariant_set() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackmpc::mpc
