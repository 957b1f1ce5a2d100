#pragma once
// The MPC for tracking of Limon, Alvarado, Alamo & Camacho (Automatica 44, 2008): the seed's
// eqs. (8)–(9), theory.md A.2–A.5. The artificial steady state (x_s, u_s) = M_θ θ (artificial
// reference r^a = y_s = N_θ θ) is a decision variable next to u(0..N−1):
//
//   min  Σ_{j<N} ‖x(j) − x_s‖²_Q + ‖u(j) − u_s‖²_R + ‖x(N) − x_s‖²_P + V_O(θ; r)
//   s.t. x(0) = x, x(j+1) = A x(j) + B u(j) (+ B_d d̂), (x(j), u(j)) ∈ Z, (x(N), θ) ∈ Γ
//
// with Γ = O^w_{∞,λ} (invariant set for tracking) or the terminal equality x(N) = x_s,
// M_θθ ∈ λZ (then V_f = 0).
//
// The QP is an OcpQp with θ as an extra input of stage 0 and an extra (constant) state of
// stages 1..N, condensed once at set-up (Condenser) and solved per sample by the hot-started
// dual active-set solver: θ is shared by every stage, so the condensed problem has only
// N·m + n_θ (+ epigraph) variables and its Hessian and constraint matrix never change. The
// per-sample work is the reference-dependent linear term, the x0-dependent bounds and the solve.
#include <memory>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/controller.hpp"
#include "trackmpc/mpc/steady_state.hpp"
#include "trackmpc/mpc/target.hpp"
#include "trackmpc/mpc/terminal.hpp"
#include "trackmpc/mpc/tracking_mpc.hpp"
#include "trackmpc/qp/explicit_qp.hpp"
#include "trackmpc/qp/problem.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc {

/// The offset cost V_O (theory.md A.3).
enum class OffsetCost : std::uint8_t {
  StateQuadratic,   ///< ‖x_s − x_t‖²_T (Limon 2008), x_t = the target calculator's x_r for r
  OutputQuadratic,  ///< the seed's ℓ_t: ‖y_s − r‖²_{Q_s} + ‖u_s‖²_{R_s}
  StateOneNorm,     ///< α‖x_s − x_t‖₁ (Ferramosca et al. 2009, exact penalty)
  StateInfNorm,     ///< α‖x_s − x_t‖_∞
};
const char* to_string(OffsetCost kind) noexcept;

struct MpcForTrackingSettings {
  Index horizon = 3;  ///< N >= 1
  Matrix Q;           ///< n x n SPD; empty = identity
  Matrix R;           ///< m x m SPD; empty = identity
  Matrix K;           ///< terminal gain (u = Kx); empty = LQR(Q, R)
  Matrix P;           ///< terminal cost; empty = LQR Riccati solution
  /// (8e): InvariantSet, or Equality (x(N) = M_x θ, M_θθ ∈ λZ, V_f = 0); None is rejected.
  TerminalKind terminal = TerminalKind::InvariantSet;
  double lambda = 0.99;  ///< the steady states are restricted to λZ (theory.md A.2)
  OffsetCost offset = OffsetCost::StateQuadratic;
  Matrix T;              ///< n x n SPD for StateQuadratic; empty = 100·P (theory.md B.2)
  Matrix Q_s;            ///< p x p SPD for OutputQuadratic; empty = 100·I
  Matrix R_s;            ///< m x m PSD for OutputQuadratic; empty = identity (may be 0)
  double alpha = 100.0;  ///< weight of the norm offset costs
  /// The epigraph variables t of the norm costs get ρ‖t‖² (ρ = epigraph_regularisation·α) so
  /// that the dense solver sees H ≻ 0; the minimiser still has t = |x_s − x_t| exactly.
  double epigraph_regularisation = 1e-6;
  /// Added to the Hessian of θ (set-up) when the chosen V_O leaves it singular (e.g. an output
  /// cost with R_s = 0 and a terminal equality: still strictly convex through the stage cost,
  /// so usually 0 is used); it is applied only if needed.
  double theta_regularisation = 1e-10;
  TargetSettings target;  ///< the calculator that provides x_t (its lambda is overridden)
  qp::QpSettings qp;
  qp::Backend backend = qp::Backend::DenseActiveSet;  ///< QP solver (set-up), docs/qp.md
  /// Condensing for DenseActiveSet (set-up): Auto pre-stabilises long, ill-conditioned horizons
  /// (docs/qp.md "Condensing"); result().qp.condensing says which was used.
  qp::Condensing condensing = qp::Condensing::Auto;
  /// The condensed QP's variables (DenseActiveSet with plain condensing, set-up; docs/mpc.md
  /// "Terminal-state coordinates"): Auto replaces the last inputs by (x(N), θ) when that narrows
  /// the rows (Γ's rows then touch only those n + n_θ variables); the QP and its solution are
  /// the same. qp_coordinates() says which was used.
  QpCoordinates qp_coordinates = QpCoordinates::Auto;
  /// Previewed references (docs/mpc.md): 0 = set-point (r(k) only, the cost above); N = the
  /// horizon: control() reads r(k..k+N) and the cost gains
  ///   Σ_{j<N} ‖C x(j) + D u(j) + D_d d̂ − r(k+j)‖²_{Q_preview}
  ///     + ‖C x(N) + D u_s + D_d d̂ − r(k+N)‖²_{Q_preview},
  /// while V_O and x_t use r(k+N) (the artificial steady state is the terminal one). The
  /// constraints (Γ or the terminal equality) do not depend on r.
  Index preview = 0;
  Matrix Q_preview;  ///< p x p PSD, non-zero; required iff preview > 0

  /// A Γ built before for the same model, Z, K, λ and disturbance model (another controller's
  /// shared_invariant_set(), e.g. of another horizon or setpoint) to reuse instead of running
  /// Gilbert–Tan again; checked at set-up (A_w and W_λ must match). Empty: computed here.
  std::shared_ptr<const InvariantSetForTracking> invariant_set;
  /// Z_f ⊆ Z for Γ only (W_λ and the Gilbert–Tan run use Z_f instead of Z): Γ is then an
  /// admissible invariant set for tracking of Z — not the maximal one — with fewer rows when
  /// Z_f has a simpler description (e.g. a coarser polygon inscribed in Z's). Empty (no
  /// x_min): Z. Set-up checks Z_f ⊆ Z (LPs) and throws InvalidArgument naming
  /// settings.terminal_constraints otherwise.
  Constraints terminal_constraints;
  int max_set_iterations = 200;
  double tol_state = 1e-9;
};

/// The core's (x_s, u_s) is the artificial steady state and y_s = N_θθ (+ N_d d̂) the
/// artificial reference r^a of (8).
struct MpcForTrackingResult : ControlResult {
  Vector theta;
  Vector x_t;                ///< target state used by the state offset costs (else size 0)
  double offset_cost = 0.0;  ///< V_O at the optimum (cost includes it)
};

class MpcForTracking final : public Controller {
 public:
  /// Allocates: parametrisation, LQR, Γ (Gilbert–Tan), OcpQp, condensation, solver. Throws on
  /// invalid data (argument named).
  MpcForTracking(const model::LinearModel& model, const Constraints& constraints,
                 const MpcForTrackingSettings& settings = {},
                 const estimation::DisturbanceModel& disturbance = {});
  ~MpcForTracking() override;
  MpcForTracking(MpcForTracking&&) noexcept;
  MpcForTracking& operator=(MpcForTracking&&) noexcept;

  const char* name() const noexcept override { return "mpc_for_tracking"; }
  Index nx() const noexcept override;
  Index nu() const noexcept override;
  Index ny() const noexcept override;
  Index nd() const noexcept override;
  /// settings.preview: control() reads columns 0..preview of r.
  Index preview() const noexcept override;
  /// Real-time safe: one target solve (state offset costs only) and one QP. r: p x (>= 1 +
  /// preview), column j = r(k+j), column `preview` for V_O and x_t (fewer columns: InvalidInput
  /// and the fallback; more are ignored); d_hat: size n_d or empty (d̂ = 0), the corrected model
  /// (11) in (8b), (9).
  const MpcForTrackingResult& control(const VectorCRef& x, const MatrixCRef& r,
                                      const VectorCRef& d_hat) noexcept override;
  const MpcForTrackingResult& control(const VectorCRef& x, const MatrixCRef& r) noexcept {
    return control(x, r, no_disturbance());
  }
  const MpcForTrackingResult& result() const noexcept override;
  void reset() noexcept override;

  // ---- set-up-time analysis (allocating) ----
  /// The feasible (x, u(0..N−1), θ) of P_N^t as a polyhedron (independent of r).
  sets::Polyhedron feasible_set_lifted(const Vector& d_hat = Vector()) const;
  /// X_N^t projected onto (x_i, x_j).
  sets::Polygon feasible_set(Index i = 0, Index j = 1, const Vector& d_hat = Vector()) const;
  /// Proj_x Γ onto (x_i, x_j) (InvariantSet), or Proj_x of the admissible steady states
  /// (Equality); at d̂ (default 0).
  sets::Polygon terminal_projection(Index i = 0, Index j = 1, const Vector& d_hat = Vector()) const;
  /// Proj_x Z_s onto (x_i, x_j) (the box of admissible steady states' x).
  sets::Polygon steady_state_projection(Index i = 0, Index j = 1) const;
  bool is_feasible(const Vector& x, const Vector& d_hat = Vector()) const;

  Index horizon() const noexcept;
  const Matrix& K() const noexcept;
  const Matrix& P() const noexcept;
  const model::LinearModel& model() const noexcept;  ///< the prediction model
  const Constraints& constraints() const noexcept;   ///< Z
  const MpcForTrackingSettings& settings() const noexcept;
  const SteadyStateParametrisation& parametrisation() const noexcept;
  SteadyStateTarget& target() noexcept;
  const InvariantSetForTracking& invariant_set() const;
  /// Γ as the immutable shared object (empty without the invariant-set terminal): give it to
  /// other controllers' settings.invariant_set so that Γ is computed once.
  std::shared_ptr<const InvariantSetForTracking> shared_invariant_set() const noexcept;
  /// Dimensions of the QP solved (variables, inequality rows): the pre-stabilised one when
  /// set-up chose it (condensing()), whose bounded inputs are general rows.
  Index qp_variables() const noexcept;
  Index qp_constraints() const noexcept;
  /// What set-up chose for settings.condensing: Plain or Prestabilised (DenseActiveSet), None
  /// (the OcpQp backends, and Auto's sparse choice); also in every result's qp.condensing.
  qp::Condensing condensing() const noexcept;
  /// The QP solver that runs: settings.backend, or RiccatiIpm where Auto (settings.condensing,
  /// with the DenseActiveSet backend) chose the sparse path (docs/qp.md "Automatic choice").
  qp::Backend backend() const noexcept;
  /// What set-up chose for settings.qp_coordinates: Inputs or TerminalState.
  QpCoordinates qp_coordinates() const noexcept;
  /// The condensed QP as a parametric QP over the parameter control() builds, p = (x, r, d̂)
  /// (OutputQuadratic offset cost, no preview), over the box [p_min, p_max]: for explicit MPC
  /// (mpc::ExplicitMpcForTracking, qp::ExplicitQp). Its variables start with u(0), then θ.
  /// Set-up code; InvalidArgument naming settings.offset / settings.preview / settings.backend
  /// when the controller's parameter is not (x, r, d̂) or its QP is not condensed, DimensionError
  /// for a box of the wrong size.
  qp::ParametricQp parametric_qp(const Vector& p_min, const Vector& p_max) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackmpc::mpc
