#pragma once
// Private helpers shared by TrackingMpc and MpcForTracking.
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/timer.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/target.hpp"
#include "trackmpc/mpc/tracking_mpc.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc::detail {

/// Inequality and equality rows G v <= h, G_eq v = h_eq over v = (x, u(0..N−1), extra).
struct LiftedRows {
  Matrix G, G_eq;
  Vector h, h_eq;
  void append(const Matrix& rows, const Vector& rhs);
  void append_eq(const Matrix& rows, const Vector& rhs);
};

/// The stage constraints (x(j), u(j)) ∈ Z for j = 0..N−1 and x(N) ∈ X (the state box) of the
/// predictions x(j+1) = A x(j) + B u(j) + w (w = B_d d̂), over v = (x, U, extra) with
/// `n_extra` trailing columns. Also returns the terminal prediction x(N) = Phi_N x + Gam_N U + c_N.
LiftedRows stage_rows(const model::LinearModel& model, const Constraints& z, Index N,
                      const Vector& w, Index n_extra, Matrix& Phi_N, Matrix& Gam_N, Vector& c_N);

/// Throws unless M is a symmetric positive definite n x n matrix (argument `name`).
void check_weight(const Matrix& M, Index n, const char* name, bool definite = true);

/// vᵀ M v without a temporary (an Eigen `v.dot(M * v)` evaluates M v into a heap temporary).
/// Real-time safe.
inline double quadratic(const Matrix& M, const VectorCRef& v) noexcept {
  double s = 0.0;
  for (Index j = 0; j < v.size(); ++j) s += v(j) * M.col(j).dot(v);
  return s;
}

/// Clamp u into [lo, hi] in place (real-time safe).
void clamp(VectorRef u, const Vector& lo, const Vector& hi) noexcept;

/// True if the lifted feasible set {v = (x, rest)} has a point with these first coordinates x,
/// i.e. x lies in its projection (one LP; set-up code).
bool has_completion(const sets::Polyhedron& lifted, const Vector& x);

/// The target calculator's settings inside a controller: Z_s = λZ with the controller's λ. A
/// `target.lambda` other than its default and the controller's λ, or a custom Z_s, is rejected
/// (InvalidArgument naming settings.target.lambda / settings.target.use_custom_set) rather than
/// silently overridden: the terminal ingredients are built for λZ.
TargetSettings controller_target_settings(const TargetSettings& target, double lambda);

/// Throws unless the horizon N >= 1 and λ ∈ (0, 1) (errors name "settings.horizon/lambda").
void check_horizon_lambda(Index horizon, double lambda);

/// The bound on the condensed QP's memory checked at set-up (docs/mpc.md "Sizes"): 2 GiB.
inline constexpr double kMaxCondensedBytes = 2.0 * 1024.0 * 1024.0 * 1024.0;
/// A lower estimate of the bytes the condensed QP of nz variables and n_c general rows takes with
/// the dense solver: 8·(6 nz² + 4 n_c nz + (n_c + nz)²) (H, H⁻¹ and its factors, the condensed
/// constraint rows and their H⁻¹ products, the dual Gram matrix of all rows; measured RSS of the
/// whole run is about 1.7x this, e.g. 282 MB against 161 MB at N = 600 on the seed's system; the
/// Gram matrix is counted although the solver stores it only up to 128 rows).
double condensed_qp_bytes(double nz, double n_c);
/// Throws InvalidArgument("settings.horizon") stating the memory the condensed QP would need when
/// condensed_qp_bytes exceeds kMaxCondensedBytes; nz = N·m + extra_variables and n_c = N·(n +
/// general rows of Z) (condensed state rows). Called before anything of size N is allocated.
void check_condensed_size(Index horizon, const model::LinearModel& model, const Constraints& z,
                          Index extra_variables);

/// The weights both controllers share: Q = I and R = I when empty, K and P from the LQR of
/// (A, B, Q, R) when empty; all validated, errors naming "settings.<field>".
void resolve_lqr_weights(const model::LinearModel& model, Matrix& Q, Matrix& R, Matrix& K,
                         Matrix& P);

/// d̂ of the set-up analysis functions: `zero` when d is empty, else d checked (size, finite;
/// errors name "d_hat").
Vector disturbance_or_zero(const Vector& d, const Vector& zero);

/// x within tol of the state box of Z: (6c)/(8c) at j = 0, which the OcpQp does not carry
/// (it has no stage-0 state bounds). Real-time safe.
bool in_state_box(const VectorCRef& x, const Constraints& Z, double tol) noexcept;

/// Reads u(0..N−1) off the condensed QP's solution z, rolls out x(k+1) = A x(k) + B u(k) (+ w
/// when `with_w`) from x(0) = x into x_pred, u_pred (preallocated) and returns the stage cost
/// Σ_k ‖x(k) − x_ref‖²_Q + ‖u(k) − u_ref‖²_R. e_tmp, u_tmp are n- and m-workspaces. Real-time safe.
double rollout_stage_cost(const model::LinearModel& model, const qp::Condenser& condenser,
                          const Vector& z, const VectorCRef& x, bool with_w, const Vector& w,
                          const Vector& x_ref, const Vector& u_ref, const Matrix& Q,
                          const Matrix& R, Matrix& x_pred, Matrix& u_pred, Vector& e_tmp,
                          Vector& u_tmp) noexcept;

/// The preview settings both controllers share (docs/mpc.md "Previewed references"): preview
/// is 0 (set-point behaviour; Q_preview must then be empty) or the horizon N, and Q_preview is a
/// non-zero p x p symmetric positive semidefinite matrix when preview > 0. Errors name
/// "settings.preview" / "settings.Q_preview".
void check_preview(Index preview, Index horizon, const Matrix& Q_preview, Index p);

/// The preview cost of a predicted plan (x_pred n x (N+1), u_pred m x N) against the window
/// (p x (>= N+1), column j = r(k+j)):
///   Σ_{j<N} ‖C x(j) + D u(j) + D_d d̂ − r(k+j)‖²_{Q_p} + ‖C x(N) + D u_s + D_d d̂ − r(k+N)‖²_{Q_p}
/// (the last term with the terminal steady input u_s). `Dd` is used when `with_d`. y_tmp is a
/// p-workspace. Real-time safe.
double preview_cost(const model::LinearModel& model, const Matrix& Dd, bool with_d,
                    const VectorCRef& d, const Matrix& x_pred, const Matrix& u_pred,
                    const Vector& u_s, const MatrixCRef& window, const Matrix& Q_preview,
                    Vector& y_tmp) noexcept;

/// Copies the window's columns 0..N into p (p.size() = rows·(N+1), column-major). Real-time safe.
inline void flatten_window(const MatrixCRef& window, Index N, VectorRef out) noexcept {
  const Index p = window.rows();
  for (Index j = 0; j <= N; ++j) out.segment(j * p, p) = window.col(j);
}

/// The last optimal plan of a controller and the documented fallback (tracking_mpc.hpp
/// `Fallback`): the shifted plan while it lasts, then the terminal law u = K(x − x_ref) + u_ref,
/// or the steady input u_ref when x is invalid, clamped to the input box. `Result` is
/// TrackingMpcResult or MpcForTrackingResult. Real-time safe once set up.
class PlanMemory {
 public:
  Matrix x, u;  ///< x_pred, u_pred of the last optimal solve
  int age = 0;
  bool valid = false;

  /// Sizes result.u, x_pred (n x N+1), u_pred (m x N) and the remembered plan (set-up).
  template <class Result>
  void allocate(Result& result, Index n, Index m, Index N) {
    result.u = Vector::Zero(m);
    result.x_pred = Matrix::Zero(n, N + 1);
    result.u_pred = Matrix::Zero(m, N);
    x = result.x_pred;
    u = result.u_pred;
  }

  void clear() noexcept {
    valid = false;
    age = 0;
  }

  /// After an optimal solve: u = u_pred(0), no fallback, and the plan is remembered.
  template <class Result>
  void store(Result& result) noexcept {
    result.u = result.u_pred.col(0);
    result.fallback = Fallback::None;
    result.plan_age = 0;
    x = result.x_pred;
    u = result.u_pred;
    age = 0;
    valid = true;
  }

  /// Ends a control() call without an optimal QP: `status`, the fallback input, the time spent.
  template <class Result>
  const Result& give_up(Result& result, Status status, const Stopwatch& watch,
                        const VectorCRef& x_now, bool x_valid, const Vector& x_ref,
                        const Vector& u_ref, const Matrix& K, const Constraints& Z, Index N,
                        Vector& e_tmp) noexcept {
    result.status = status;
    fallback(result, x_now, x_valid, x_ref, u_ref, K, Z, N, e_tmp);
    result.solve_time_us = watch.elapsed_us();
    return result;
  }

 private:
  template <class Result>
  void fallback(Result& result, const VectorCRef& x_now, bool x_valid, const Vector& x_ref,
                const Vector& u_ref, const Matrix& K, const Constraints& Z, Index N,
                Vector& e_tmp) noexcept {
    if (valid && age + 1 < N) {
      ++age;
      result.u = u.col(age);
      result.fallback = Fallback::ShiftedPlan;
      result.x_pred = x;
      result.u_pred = u;
      result.plan_age = age;
      return;
    }
    valid = false;
    result.plan_age = 0;
    if (x_valid) {
      e_tmp = x_now - x_ref;
      result.u.noalias() = K * e_tmp;
      result.u += u_ref;
      result.fallback = Fallback::TerminalLaw;
    } else {
      result.u = u_ref;
      result.fallback = Fallback::SteadyInput;
    }
    clamp(result.u, Z.u_min, Z.u_max);
  }
};

}  // namespace trackmpc::mpc::detail
