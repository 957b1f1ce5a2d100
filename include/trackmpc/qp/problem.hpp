#pragma once
// The per-sample QPs of MPC: the stage-structured OcpQp and its dense (condensed) form, plus the
// settings and result types shared by every solver in qp/.
//
// Lifecycle (as in OSQP/ProxSuite): construct a problem with its dimensions (allocates), fill
// the matrices, give it to a solver's constructor/setup (allocates), then per sample change
// only data (x0, linear terms, bounds) in place and call solve() (never allocates, never
// throws, returns a Status).
#include <cstdint>
#include <limits>
#include <string_view>
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"

namespace trackmpc::qp {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// Sizes of one stage of an OcpQp.
struct StageDims {
  Index nx = 0;  ///< states at this stage
  Index nu = 0;  ///< inputs at this stage (0 at the last stage k = N)
  Index ng = 0;  ///< general two-sided constraints at this stage
};

/// Stage-structured (optimal control) QP with horizon N, stages k = 0..N:
///
///   min  sum_{k=0}^{N} ½ [x_k;u_k]ᵀ [Q_k S_kᵀ; S_k R_k] [x_k;u_k] + q_kᵀx_k + r_kᵀu_k
///   s.t. x_0 = x0                                   (given per solve)
///        x_{k+1} = A_k x_k + B_k u_k + b_k,          k = 0..N-1
///        x_lb_k <= x_k <= x_ub_k,                    k = 1..N   (stage-0 state bounds unused)
///        u_lb_k <= u_k <= u_ub_k,                    k = 0..N-1
///        g_lb_k <= D_k x_k + E_k u_k <= g_ub_k,       k = 0..N   (equal bounds = equality)
///
/// Dimensions may differ per stage (A_k is nx_{k+1} x nx_k). Free initial decision variables
/// (such as the steady-state parameter θ of the MPC for tracking) are carried as extra inputs of
/// stage 0 and extra states of stages 1..N. Infinite bounds mean "no bound".
struct OcpQp {
  OcpQp() = default;
  /// Allocates every matrix for `dims` (size N+1; dims[N].nu must be 0), all zero, bounds
  /// infinite. Throws InvalidArgument for inconsistent dimensions.
  explicit OcpQp(const std::vector<StageDims>& dims);

  Index horizon() const { return static_cast<Index>(dims.size()) - 1; }

  std::vector<StageDims> dims;
  std::vector<Matrix> A, B;        ///< k = 0..N-1
  std::vector<Vector> b;           ///< k = 0..N-1
  std::vector<Matrix> Q, S, R;     ///< k = 0..N (S_k is nu_k x nx_k)
  std::vector<Vector> q, r;        ///< k = 0..N
  std::vector<Vector> x_lb, x_ub;  ///< k = 0..N
  std::vector<Vector> u_lb, u_ub;  ///< k = 0..N
  std::vector<Matrix> D, E;        ///< k = 0..N (ng_k x nx_k, ng_k x nu_k)
  std::vector<Vector> g_lb, g_ub;  ///< k = 0..N
  Vector x0;                       ///< size dims[0].nx

  /// Set-up check: shapes, finiteness of matrices, symmetric PSD stage Hessians, lb <= ub.
  /// Throws InvalidArgument/DimensionError naming the item, e.g. "Q[2]".
  void validate() const;
};

/// Dense QP:  min ½ zᵀHz + gᵀz  s.t.  A_eq z = b_eq,  c_lb <= C z <= c_ub,  z_lb <= z <= z_ub.
struct DenseQp {
  DenseQp() = default;
  /// Allocates for nz variables, n_eq equalities and n_ineq two-sided inequalities.
  DenseQp(Index nz, Index n_eq, Index n_ineq);

  Index nz() const { return H.rows(); }
  Index n_eq() const { return A_eq.rows(); }
  Index n_ineq() const { return C.rows(); }

  Matrix H;
  Vector g;
  Matrix A_eq;
  Vector b_eq;
  Matrix C;
  Vector c_lb, c_ub;
  Vector z_lb, z_ub;

  /// Set-up check (shapes, finiteness, H symmetric PSD, lb <= ub); throws naming the item.
  void validate() const;
  /// validate() without the eigenvalue test of H (an O(n³) eigendecomposition): for solvers that
  /// prove H positive definite by factorising it anyway (the dense active set's Cholesky).
  void validate_except_definiteness() const;
};

/// Solver settings. Fields marked (set-up) are read only when the solver is set up.
struct QpSettings {
  /// Iteration cap; 0 = automatic: the dense active set allows max(200, 10·m) with m = n_eq +
  /// n_ineq + nz its rows (docs/qp.md "Iteration cap"), the interior point 200.
  int max_iterations = 0;
  double time_limit_us = 0.0;         ///< wall-clock limit per solve in µs; 0 = none
  double tol_primal = 1e-9;           ///< primal residual tolerance (absolute, inf-norm)
  double tol_dual = 1e-9;             ///< dual residual tolerance (absolute, inf-norm)
  double tol_complementarity = 1e-9;  ///< complementarity tolerance (interior point)
  bool warm_start = true;             ///< start from the previous solution (shifted for OCPs)
};

/// The QP solver behind a controller (the MPC settings' `backend`, set-up only), as ProxSuite's
/// backend choice or acados' `qp_solver` option. docs/qp.md "Backends" says which to choose.
enum class Backend : std::uint8_t {
  DenseActiveSet,  ///< condensed QP, hot-started dual active set (DenseActiveSetSolver); default
  RiccatiIpm,      ///< the OcpQp itself, Riccati interior point (RiccatiIpm)
  OcpSolver,       ///< OcpSolver: condensed active set, the IPM within the call when it fails
};
/// "dense_active_set", "riccati_ipm", "ocp_solver" (the names of scenario files and Python).
const char* to_string(Backend backend) noexcept;
/// The inverse of to_string(Backend); false (and `out` unchanged) for any other name.
bool from_string(std::string_view name, Backend& out) noexcept;

/// How a controller's QP is condensed for the DenseActiveSet backend (settings.condensing,
/// set-up only; docs/qp.md "Condensing"). The controller's result reports what was used.
enum class Condensing : std::uint8_t {
  Auto,           ///< Prestabilised if the plain condensed Hessian's condition number exceeds 1e8
  Plain,          ///< x_k = x̄_k + Γ_k z with the powers of A (Condenser)
  Prestabilised,  ///< u_k = K_k x_k + v_k with the OcpQp's Riccati gains (Prestabiliser)
  None,           ///< reported by the backends that solve the OcpQp itself (not a setting)
};
/// "auto", "plain", "prestabilised", "none".
const char* to_string(Condensing condensing) noexcept;
/// The inverse of to_string(Condensing) for the settings (auto, plain, prestabilised); false (and
/// `out` unchanged) for any other name, "none" included.
bool from_string(std::string_view name, Condensing& out) noexcept;

/// Outcome of one solve. Solutions are sized at set-up; solve() writes into them.
struct QpInfo {
  Status status = Status::NotSetUp;
  int iterations = 0;
  double objective = 0.0;
  double primal_residual = 0.0;  ///< inf-norm of constraint violation
  double dual_residual = 0.0;    ///< inf-norm of the Lagrangian gradient
  double solve_time_us = 0.0;
  /// The controllers' QPs: how the solved QP was condensed (the solvers leave it Plain).
  Condensing condensing = Condensing::Plain;
};

/// Primal-dual solution of an OcpQp. Inequality multipliers are signed, one per constraint:
/// > 0 when the upper bound is active, < 0 when the lower bound is active (as in OSQP).
struct OcpQpSolution {
  std::vector<Vector> x;      ///< k = 0..N (x[0] = x0)
  std::vector<Vector> u;      ///< k = 0..N (u[N] is empty)
  std::vector<Vector> pi;     ///< k = 0..N-1, multipliers of the dynamics x_{k+1} = ...
  std::vector<Vector> lam_x;  ///< k = 0..N
  std::vector<Vector> lam_u;  ///< k = 0..N
  std::vector<Vector> lam_g;  ///< k = 0..N
  /// Allocates for the dimensions of `qp`.
  void resize(const OcpQp& qp);
};

/// Primal-dual solution of a DenseQp (signed inequality multipliers as above).
struct DenseQpSolution {
  Vector z;
  Vector y_eq;   ///< multipliers of A_eq z = b_eq
  Vector lam_c;  ///< multipliers of c_lb <= Cz <= c_ub
  Vector lam_z;  ///< multipliers of the variable bounds
  void resize(const DenseQp& qp);
};

}  // namespace trackmpc::qp
