#pragma once
// Time allocation for waypoint trajectories: min over durations T of
//     K(T) = J(T) + ρ Σ T_i,   J = ∫‖p⁽ˢ⁾‖² of the optimal trajectory for T,
// with MINCO's analytic gradient ∂J/∂T_i (theory.md F.4, WaypointSolverT::gradient), the C²
// positivity map T = T(τ) of GCOPTER (F.4) so that the search over τ ∈ ℝᴹ is unconstrained, and
// L-BFGS with an Armijo backtracking line search (Nocedal & Wright, Alg. 7.4 / 3.1).
// Richter et al. and Mellinger & Kumar (F.2, F.3) use numerical gradients for the same problem.
#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/multicopter/waypoints.hpp"

namespace trackmpc::multicopter {

/// T(τ) = ½τ² + τ + 1 (τ > 0), 1/(½τ² − τ + 1) (τ ≤ 0): C², increasing, onto (0, ∞).
double time_from_tau(double tau) noexcept;
/// dT/dτ.
double time_from_tau_derivative(double tau) noexcept;
/// The inverse map (T > 0).
double tau_from_time(double T) noexcept;

struct TimeAllocationSettings {
  double time_weight = 1.0;          ///< ρ, energy units per second of total time
  int max_iterations = 200;          ///< L-BFGS iterations
  double gradient_tolerance = 1e-8;  ///< stop when ‖∂K/∂τ‖∞ ≤ tol · (1 + |K|)
  int memory = 8;                    ///< L-BFGS correction pairs
  int max_line_search = 40;          ///< backtracking halvings per iteration
  double armijo = 1e-4;              ///< sufficient-decrease constant
};

struct TimeAllocationResult {
  /// Optimal (gradient tolerance met, or K cannot decrease further in double precision),
  /// MaxIterations, InvalidInput (bad waypoints / initial durations) or NumericalFailure.
  Status status = Status::NotSetUp;
  int iterations = 0;
  int evaluations = 0;             ///< solves + gradients
  double initial_objective = 0.0;  ///< K at the initial durations
  double objective = 0.0;          ///< K at the final durations
  double energy = 0.0;             ///< J at the final durations
  double total_time = 0.0;         ///< Σ T_i, s
  double gradient_norm = 0.0;      ///< ‖∂K/∂τ‖∞ at the end
  double solve_time_us = 0.0;      ///< wall time of optimize()
};

/// Optimises the durations of a 3-D waypoint trajectory of order s with M segments.
/// Construction validates and allocates; optimize() and objective() are real-time safe
/// (noexcept, no allocation) but their run time depends on the iteration count.
class TimeAllocator {
 public:
  using Points = WaypointSolver::Points;
  using EndDerivatives = WaypointSolver::EndDerivatives;

  TimeAllocator(int order, int num_segments, const TimeAllocationSettings& settings = {});

  /// Rest at both ends. initial_durations (M, all > 0) start the search.
  TimeAllocationResult optimize(const Eigen::Ref<const Points>& waypoints,
                                VectorCRef initial_durations) noexcept;
  TimeAllocationResult optimize(const Eigen::Ref<const Points>& waypoints,
                                VectorCRef initial_durations,
                                const Eigen::Ref<const EndDerivatives>& head,
                                const Eigen::Ref<const EndDerivatives>& tail) noexcept;

  /// K(T) and ∂K/∂T (size M) at rest ends, e.g. to check the gradient. Real-time safe.
  Status objective(const Eigen::Ref<const Points>& waypoints, VectorCRef durations, double& value,
                   VectorRef gradient) noexcept;

  /// The optimised durations and the trajectory for them (after optimize()).
  const Vector& durations() const noexcept { return durations_; }
  const PiecewisePolynomial& trajectory() const noexcept { return solver_.trajectory(); }
  const TimeAllocationSettings& settings() const noexcept { return settings_; }

 private:
  // K and ∂K/∂τ at tau_ (writes durations_, grad_).
  bool evaluate(const Eigen::Ref<const Points>& q, const Eigen::Ref<const EndDerivatives>& head,
                const Eigen::Ref<const EndDerivatives>& tail, const Vector& tau, double& value,
                Vector& grad_tau) noexcept;
  // L-BFGS: direction_ = −H ∇K by the two-loop recursion over the `stored` newest pairs (a
  // scaled steepest descent when there are none, or when the result is no descent direction);
  // returns the slope ∇Kᵀ direction_.
  double lbfgs_direction(int& stored, int newest, double gnorm) noexcept;
  // Stores the pair (Δτ, Δ∇K) of an accepted step if its curvature is positive.
  void lbfgs_store(int& stored, int& newest) noexcept;

  TimeAllocationSettings settings_;
  int m_ = 0;
  WaypointSolver solver_;
  EndDerivatives rest_;
  Vector durations_, grad_T_, tau_, grad_, trial_tau_, trial_grad_, direction_, alpha_, rho_;
  Matrix S_, Y_;
  Points grad_q_;
  int evaluations_ = 0;
};

}  // namespace trackmpc::multicopter
