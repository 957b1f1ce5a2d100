#pragma once
// The controller interface every controller of mpc/ implements: one call shape
//   control(x, r, d̂)
// with r a reference window r(k), r(k+1), ... (columns; see mpc::Reference::window) and d̂ the
// disturbance estimate of the corrected prediction model (11) (empty: d̂ = 0 / no disturbance
// model), and one result core that every controller fills. sim::ClosedLoop drives any
// Controller; a user's own controller derives from it too.
//
// Real-time contract (as for every control() of the library): noexcept, no allocation after
// construction, a Status in the result; a controller that cannot solve applies its documented
// fallback and says so.
#include <cstdint>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/qp/problem.hpp"

namespace trackmpc::mpc {

/// Terminal ingredients: eq. (6d) of the standard tracking MPC, (8e) of the MPC for tracking.
enum class TerminalKind : std::uint8_t {
  /// V_f = ‖x(N) − x_s‖²_P with the LQR terminal law; x(N) ∈ X_f(r) = x_r ⊕ O_∞(r) for (6),
  /// (x(N), θ) ∈ Γ = O^w_{∞,λ} for (8).
  InvariantSet,
  Equality,  ///< V_f = 0 and x(N) = x_s (the seed's "particular case")
  None,  ///< V_f = ‖x(N) − x_s‖²_P, no terminal constraint (no stability guarantee; (6) only)
};
const char* to_string(TerminalKind kind) noexcept;

/// The decision variables of the condensed QP (DenseActiveSet with plain condensing, set-up;
/// docs/mpc.md "Terminal-state coordinates"). The QP and its solution are the same in both.
enum class QpCoordinates : std::uint8_t {
  /// TerminalState when the QP has at least 3·n_N variables (n_N = dim x(N), with θ), the rows'
  /// nonzero column bands shrink to <= 60 % (many terminal rows, e.g. the invariant set Γ) and
  /// the Hessian's estimated condition number stays below max(100·plain, 1e6); else Inputs.
  Auto,
  Inputs,  ///< z = the condensed inputs (u(0), θ, u(1), ..., u(N−1))
  /// n_N of the inputs (chosen by pivoted QR on the columns of x(N)'s prediction matrix)
  /// replaced by the scaled terminal state (x(N), θ): the terminal rows touch only those.
  TerminalState,
};
const char* to_string(QpCoordinates kind) noexcept;

/// What control() applied when the QP could not be solved.
enum class Fallback : std::uint8_t {
  None,         ///< the optimal u*(0) was applied
  ShiftedPlan,  ///< the previous optimal plan, shifted by the steps since it was computed
  TerminalLaw,  ///< u = K(x − x_s) + u_s clipped to the input box (no plan left)
  SteadyInput,  ///< u = u_s clipped to the input box (the state itself was invalid)
};
const char* to_string(Fallback fallback) noexcept;

/// The result core every controller fills; sized at construction, overwritten by each call.
/// Controllers extend it with what only they compute (TrackingMpcResult, MpcForTrackingResult).
struct ControlResult {
  Status status = Status::NotSetUp;  ///< Optimal, or why not (the fallback was applied then)
  Fallback fallback = Fallback::None;
  Vector u;  ///< the input to apply (u*(0), or the fallback's), size m
  /// The steady state the controller steers to: the target (x_r, u_r) of (5) for the tracking
  /// MPC and the target + LQR law, the artificial steady state of (8) for the MPC for tracking;
  /// y_s = C x_s + D u_s (+ D_d d̂) is the (artificial) reference r^a.
  Vector x_s, u_s, y_s;
  Matrix x_pred;      ///< n x (N+1) predicted states (last optimal plan on a fallback; N = 0: x)
  Matrix u_pred;      ///< m x N predicted inputs
  int plan_age = 0;   ///< samples since x_pred/u_pred were computed (0 when optimal)
  double cost = 0.0;  ///< optimal cost of the controller's problem (without ½)
  qp::QpInfo qp;      ///< the last QP solve: status, iterations (all QPs of the call), residuals
  double solve_time_us = 0.0;  ///< whole control() call, µs
};

class Controller {
 public:
  virtual ~Controller() = default;

  /// A short name ("tracking_mpc", "mpc_for_tracking", "target_lqr", ...).
  virtual const char* name() const noexcept = 0;
  virtual Index nx() const noexcept = 0;  ///< state size n
  virtual Index nu() const noexcept = 0;  ///< input size m
  virtual Index ny() const noexcept = 0;  ///< output (reference) size p
  virtual Index nd() const noexcept = 0;  ///< disturbance-estimate size (0: no disturbance model)
  /// Future reference samples read beyond r(k): control() reads columns 0..preview() of r
  /// (0 for the set-point controllers, which read r(k) only).
  virtual Index preview() const noexcept { return 0; }

  /// Real-time safe. x: size n; r: p x (>= 1 + preview()) with r(k+j) in column j; d_hat: size
  /// nd() or empty (d̂ = 0). Wrong sizes or non-finite data give status InvalidInput and the
  /// fallback input.
  virtual const ControlResult& control(const VectorCRef& x, const MatrixCRef& r,
                                       const VectorCRef& d_hat) noexcept = 0;
  /// The same with d̂ = 0.
  const ControlResult& control(const VectorCRef& x, const MatrixCRef& r) noexcept {
    return control(x, r, no_disturbance());
  }
  virtual const ControlResult& result() const noexcept = 0;
  /// Forget the stored plan (fallback) and the solver's warm start. Real-time safe.
  virtual void reset() noexcept = 0;

 protected:
  // Copies are not meaningful for solver state; moves go through the derived classes only
  // (no slicing through a base reference).
  Controller() = default;
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;
  Controller(Controller&&) noexcept = default;
  Controller& operator=(Controller&&) noexcept = default;
  /// An empty vector (d̂ omitted).
  static const Vector& no_disturbance() noexcept;
};

}  // namespace trackmpc::mpc
