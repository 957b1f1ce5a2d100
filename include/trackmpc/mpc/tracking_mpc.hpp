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
#include "trackmpc/mpc/controller.hpp"
#include "trackmpc/mpc/steady_state.hpp"
#include "trackmpc/mpc/target.hpp"
#include "trackmpc/mpc/terminal.hpp"
#include "trackmpc/qp/problem.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc {

struct TrackingMpcSettings {
  Index horizon = 3;  ///< N >= 1
  Matrix Q;           ///< n x n, symmetric positive definite; empty = identity
  Matrix R;           ///< m x m, symmetric positive definite; empty = identity
  Matrix K;           ///< m x n terminal gain (u = Kx); empty = LQR(Q, R)
  Matrix P;           ///< n x n terminal cost; empty = the LQR Riccati solution
  TerminalKind terminal = TerminalKind::InvariantSet;
  double lambda = 0.99;   ///< Z_s = λZ for the target (and the slice of Γ), λ ∈ (0, 1)
  TargetSettings target;  ///< target calculator; its lambda/use_custom_set are overridden
  qp::QpSettings qp;      ///< settings of the chosen QP backend (and of the target QP)
  qp::Backend backend{};  ///< QP solver (set-up), default DenseActiveSet; docs/qp.md
  /// Condensing for DenseActiveSet (set-up): Auto pre-stabilises long, ill-conditioned horizons
  /// (docs/qp.md "Condensing"); result().qp.condensing says which was used.
  qp::Condensing condensing = qp::Condensing::Auto;
  /// Previewed references (docs/mpc.md): 0 = set-point (r(k) only); N = the horizon: control()
  /// reads r(k..k+N), the target (x_r, u_r) and X_f are computed for r(k+N) and the cost gains
  ///   Σ_{j<N} ‖C x(j) + D u(j) + D_d d̂ − r(k+j)‖²_{Q_preview}
  ///     + ‖C x(N) + D u_r + D_d d̂ − r(k+N)‖²_{Q_preview}.
  Index preview = 0;
  Matrix Q_preview;  ///< p x p PSD, non-zero; required iff preview > 0
  /// A Γ built before for the same model, Z, K, λ and disturbance model (another controller's
  /// shared_invariant_set(), e.g. of another horizon or setpoint) to reuse instead of running
  /// Gilbert–Tan again; checked at set-up (A_w and W_λ must match). Empty: computed here.
  std::shared_ptr<const InvariantSetForTracking> invariant_set;
  int max_set_iterations = 200;  ///< Gilbert–Tan cap (set-up)
  double tol_state = 1e-9;       ///< x(0) ∈ X is checked with this tolerance
};

/// Output of control(); sized at construction and overwritten by every call. The core
/// (ControlResult) holds the setpoint (x_s, u_s, y_s) = the target (x_r, u_r) of (5) used.
struct TrackingMpcResult : ControlResult {
  bool target_admissible = false;  ///< r itself is reachable in Z_s
};

class TrackingMpc final : public Controller {
 public:
  /// Allocates and validates everything (throws InvalidArgument naming the argument: N = 0,
  /// weights not positive definite, empty constraint set, ...; NumericalError if O_∞ is not
  /// finitely determined).
  TrackingMpc(const model::LinearModel& model, const Constraints& constraints,
              const TrackingMpcSettings& settings = {},
              const estimation::DisturbanceModel& disturbance = {});
  ~TrackingMpc() override;
  TrackingMpc(TrackingMpc&&) noexcept;
  TrackingMpc& operator=(TrackingMpc&&) noexcept;

  const char* name() const noexcept override { return "tracking_mpc"; }
  Index nx() const noexcept override;
  Index nu() const noexcept override;
  Index ny() const noexcept override;
  Index nd() const noexcept override;
  /// settings.preview: control() reads columns 0..preview of r.
  Index preview() const noexcept override;
  /// Real-time safe. r: p x (>= 1 + preview) (column j = r(k+j); the target is computed for
  /// column `preview`; a p-vector will do without preview; fewer columns give InvalidInput and
  /// the fallback, more are ignored); d_hat: size
  /// n_d or empty (d̂ = 0): with d̂ the target and predictions use the corrected model (11).
  /// A wrong size or NaN gives status InvalidInput and a fallback.
  const TrackingMpcResult& control(const VectorCRef& x, const MatrixCRef& r,
                                   const VectorCRef& d_hat) noexcept override;
  const TrackingMpcResult& control(const VectorCRef& x, const MatrixCRef& r) noexcept {
    return control(x, r, no_disturbance());
  }
  const TrackingMpcResult& result() const noexcept override;
  void reset() noexcept override;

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
  /// What set-up chose for settings.condensing: Plain or Prestabilised (DenseActiveSet), None
  /// (the OcpQp backends, and Auto's sparse choice); also in every result's qp.condensing.
  qp::Condensing condensing() const noexcept;
  /// The QP solver that runs: settings.backend, or RiccatiIpm where Auto (settings.condensing,
  /// with the DenseActiveSet backend) chose the sparse path (docs/qp.md "Automatic choice").
  qp::Backend backend() const noexcept;
  SteadyStateTarget& target() noexcept;
  /// Γ (InvariantSet only; throws InvalidArgument otherwise).
  const InvariantSetForTracking& invariant_set() const;
  /// Γ as the immutable shared object (empty without the invariant-set terminal): give it to
  /// other controllers' settings.invariant_set so that Γ is computed once.
  std::shared_ptr<const InvariantSetForTracking> shared_invariant_set() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackmpc::mpc
