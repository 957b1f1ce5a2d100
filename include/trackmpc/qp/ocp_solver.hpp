#pragma once
// The project's default OcpQp solver: the condensed dual active-set method, hot-started from
// the previous working set (fast on short horizons and when the active set changes little),
// with the Riccati interior-point method as the fallback within the same call (long horizons,
// semidefinite condensed Hessians, or an active-set solve that hits its iteration cap or time
// budget). The rule is in docs/qp_ipm.md ("Default solver").
//
// Lifecycle: OcpSolver(qp, settings) validates and allocates (both solvers); solve(qp) never
// allocates, never throws.
#include "trackmpc/core/status.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/problem.hpp"
#include "trackmpc/qp/riccati_ipm.hpp"

namespace trackmpc::qp {

/// Choice rule of OcpSolver (set-up).
struct OcpSolverOptions {
  /// Condense only if the condensed QP has at most this many variables (Σ_k nu_k); above it
  /// the O(N²) condensed data make the Riccati IPM the better choice.
  Index max_condensed_variables = 200;
  /// Iteration cap of one hot-started active-set solve; 0 = 4·(variables + constraints). When
  /// reached, the same call continues with the IPM.
  int active_set_max_iterations = 0;
  /// Share of QpSettings::time_limit_us the active-set solver may use before the IPM takes over
  /// (only when a time limit is set).
  double active_set_time_share = 0.5;
  /// Force one method (for comparisons): 0 = rule, 1 = active set only, 2 = IPM only.
  int force = 0;
};

class OcpSolver {
 public:
  enum class Method { ActiveSet, InteriorPoint };

  /// Validates `qp` and sets up the Riccati IPM and, if the rule allows it, the condensing and
  /// the dense active-set solver (allocates; throws InvalidArgument/DimensionError).
  explicit OcpSolver(const OcpQp& qp, const QpSettings& settings = {},
                     const OcpSolverOptions& options = {});

  /// Solves with the current data of `qp`. The matrices (A, B, Q, S, R, D, E) must be those of
  /// set-up when the active set is in use (call update_matrices() after changing them); x0,
  /// q, r, b and all bounds may change freely. Real-time safe. Statuses as RiccatiIpm.
  Status solve(const OcpQp& qp) noexcept;

  /// Re-reads the matrices of `qp` for the condensed solver (set-up cost, allocates).
  void update_matrices(const OcpQp& qp);

  const OcpQpSolution& solution() const noexcept { return *solution_; }
  /// Info of the call: status and residuals of the method that produced the solution;
  /// iterations and solve time summed over both methods when the IPM took over.
  const QpInfo& info() const noexcept { return info_; }
  /// Method that produced the last solution.
  Method last_method() const noexcept { return last_; }
  /// True if the condensed active-set solver is available for this problem.
  bool active_set_enabled() const noexcept { return use_active_set_; }
  QpSettings& settings() noexcept { return settings_; }
  /// Real-time safe: the next solve starts cold (empty working set, IPM cold start).
  void reset_warm_start() noexcept {
    ipm_.reset_warm_start();
    if (use_active_set_) active_set_.reset_warm_start();
  }

 private:
  QpSettings settings_;
  OcpSolverOptions options_;
  RiccatiIpm ipm_;
  bool use_active_set_ = false;
  Condenser condenser_;
  DenseQp dense_;
  DenseActiveSetSolver active_set_;
  OcpQpSolution dense_solution_;
  const OcpQpSolution* solution_ = nullptr;
  QpInfo info_;
  Method last_ = Method::InteriorPoint;
  int as_cap_ = 0;
};

}  // namespace trackmpc::qp
