#pragma once
// The dense active set on the QP reduced by its equality rows (variable reduction: Gill, Murray
// and Wright, "Practical Optimization", 1981, §5.1.3; Nocedal and Wright, "Numerical
// Optimization", 2nd ed., §15.3). The equality rows E z = b of a DenseQp — its A_eq rows and the
// C rows whose two bounds are equal at set-up (the MPC for tracking's terminal x(N) = x_s and
// steady-state rows (A − I)x_s + B u_s = 0) — are eliminated once at set-up: n_eq basic variables
// z_B with a well-conditioned square block E_B are chosen among those that the fewest inequality
// rows involve (for the MPC for tracking: θ itself, so the rows keep their sparsity), and
//
//   z_B = E_B⁻¹ b + M y,   z_N = y,   M = −E_B⁻¹ E_N,
//
// so the reduced QP in y has n − n_eq variables and only inequalities:
//
//   min ½ yᵀH_r y + g_rᵀy   s.t.  c_lb − C_B z0_B <= (C_N + C_B M) y <= c_ub − C_B z0_B,
//                                 z_lb_B − z0_B <= M y <= z_ub_B − z0_B,   z_lb_N <= y <= z_ub_N,
//   H_r = ZᵀHZ,  g_r = g_N + Mᵀg_B + (H_NB + MᵀH_BB) z0_B,   z0_B = E_B⁻¹ b,   Z = [M; I].
//
// The matrices of the reduced QP are computed at set-up; per solve only O((n + m)·n_eq) work
// maps the vectors, then the hot-started DenseActiveSetSolver solves the reduced QP, and the
// equality multipliers follow from the stationarity rows of the basic variables,
// E_Bᵀ y_eq = −(Hz + g + C_otherᵀλ_c + λ_z)_B. docs/qp.md "Equality rows eliminated".
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/problem.hpp"

namespace trackmpc::qp {

class ReducedDenseSolver {
 public:
  ReducedDenseSolver() = default;
  /// Validates `qp`, eliminates its equality rows and sets the reduced solver up (allocates).
  /// Throws InvalidArgument("qp", ...) when the equality rows are linearly dependent or leave
  /// no free variable, InvalidArgument("H", ...) when the reduced Hessian ZᵀHZ is not positive
  /// definite (H itself need only be positive definite on the equalities' null space), and what
  /// DenseQp::validate_except_definiteness() throws for other invalid data.
  explicit ReducedDenseSolver(const DenseQp& qp, const QpSettings& settings = {});

  /// Real-time safe: solves with the vectors of `qp` and the matrices given at set-up. The rows
  /// that were equalities at set-up must stay equalities (c_lb == c_ub), else InvalidInput.
  /// Statuses as DenseActiveSetSolver::solve(); info() holds the reduced QP's residuals and
  /// iterations and the objective of the full QP.
  Status solve(const DenseQp& qp) noexcept;

  /// The last solution in the layout of the full QP (z, y_eq, lam_c, lam_z as for
  /// DenseActiveSetSolver; the multipliers of eliminated C rows in lam_c).
  const DenseQpSolution& solution() const noexcept { return solution_; }
  const QpInfo& info() const noexcept { return info_; }
  /// Real-time safe: the next solve starts from the empty working set.
  void reset_warm_start() noexcept { reduced_solver_.reset_warm_start(); }

  /// Settings of the solver of the reduced QP (tolerances apply to the reduced QP).
  QpSettings& settings() noexcept { return reduced_solver_.settings(); }
  Index nz() const noexcept { return n_; }
  /// Number of eliminated equality rows (n_eq of the reduced form).
  Index n_eliminated() const noexcept { return n_eq_; }
  /// The reduced QP as last solved, and its solver.
  const DenseQp& reduced_qp() const noexcept { return reduced_; }
  const DenseActiveSetSolver& reduced_solver() const noexcept { return reduced_solver_; }

 private:
  void choose_basis(const DenseQp& qp, const Matrix& E);  // basic_ and free_
  void eliminate(const DenseQp& qp);                      // M, the reduced matrices
  bool load_vectors(const DenseQp& qp) noexcept;          // reduced vectors from qp's
  void expand(const DenseQp& qp) noexcept;                // full solution from the reduced one

  Index n_ = 0, n_eq_ = 0, n_red_ = 0;
  Index m_eq_ = 0, m_c_ = 0;
  std::vector<Index> eq_c_rows_;    // C rows eliminated as equalities
  std::vector<Index> kept_c_rows_;  // the other C rows, in order
  std::vector<Index> basic_;        // B: the eliminated variables, one per equality row
  std::vector<Index> free_;         // N: the reduced variables y, ascending
  // Row-major for the per-solve loops (small: Eigen's product dispatch would cost more than
  // the arithmetic at n_eq = 4).
  RowMatrix E_;     // the equality rows [A_eq; C_eq] (n_eq x n)
  RowMatrix Einv_;  // E_B⁻¹ (n_eq x n_eq)
  RowMatrix M_;     // −E_B⁻¹E_N (n_eq x n_red)
  RowMatrix W_;   // [Mᵀ  K] with K = H_NB + MᵀH_BB (n_red x 2·n_eq): g_r = g_N + W (g_B; z0_B)
  RowMatrix HB_;  // rows B of H (n_eq x n)
  RowMatrix HBB_;  // H_BB
  RowMatrix CB_;   // columns B of the kept C rows (n_kept x n_eq)
  DenseQp reduced_;
  DenseActiveSetSolver reduced_solver_;
  DenseQpSolution solution_;
  QpInfo info_;
  Vector rhs_, v_, rb_;  // v_ = (g_B; z0_B)
};

}  // namespace trackmpc::qp
