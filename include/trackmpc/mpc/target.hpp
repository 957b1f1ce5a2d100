#pragma once
// Steady-state target optimisation, the seed's eq. (5) (Rao & Rawlings 1999; Muske 1997):
//   (x_r, u_r) = argmin ‖C x_s + D u_s (+ D_d d̂) − r‖²_{Q_s} + ‖u_s‖²_{R_s}
//                s.t. x_s = A x_s + B u_s (+ B_d d̂),  (x_s, u_s) ∈ Z_s,
// with Z_s = λZ (scaled about (0,0) or Constraints::center) or a user-given polytope, solved as a
// small QP in the steady-state parameter θ of theory.md A.1.
#include <memory>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/steady_state.hpp"
#include "trackmpc/qp/problem.hpp"

namespace trackmpc::mpc {

struct TargetSettings {
  Matrix Q_s;            ///< p x p, symmetric positive definite; empty = identity
  Matrix R_s;            ///< m x m, symmetric positive semidefinite; empty = identity
  double lambda = 0.99;  ///< Z_s = center + λ(Z − center), λ ∈ (0, 1]
  /// If true, Z_s is `custom_set` instead of λZ (it must lie inside Z: checked at set-up).
  bool use_custom_set = false;
  Constraints custom_set;
  /// Muske (1997): first look for a steady state with y_s = r exactly (minimising
  /// ‖u_s‖²_{R_s}); only if there is none (r not admissible) solve the least-squares problem (5).
  /// With false, (5) is solved directly, so a penalised ‖u_s‖² may leave y_s ≠ r even when r
  /// is admissible.
  bool exact_first = true;
  /// |y_s − r|_∞ below this counts as "r reached" (admissible).
  double tol_reached = 1e-7;
  /// ε‖x_s‖² added to the cost when ℓ_t alone is not strictly convex in θ (a steady state with
  /// y_s = 0 and u_s = 0 but x_s ≠ 0 exists); it picks the minimum-norm x_s among the optima.
  double regularisation = 1e-8;
  /// Throw InvalidArgument at set-up if not every output value has a steady state (theory C).
  /// When false the rank condition is still checked and reported (reachability_message()).
  bool require_every_output_reachable = false;
  qp::QpSettings qp;  ///< settings of the project's dense QP solver
};

/// Result of one target solve (sized at set-up; solve() overwrites it).
struct TargetResult {
  Status status = Status::NotSetUp;  ///< Optimal, PrimalInfeasible (Z_s empty for this d̂), ...
  bool admissible = false;           ///< r reached: |y_s − r|_∞ <= tol_reached
  Vector x_s, u_s, y_s, theta;       ///< the steady state (x_r, u_r), its output and θ
  double cost = 0.0;   ///< ℓ_t(x_s, u_s, r) = ‖y_s − r‖²_{Q_s} + ‖u_s‖²_{R_s}
  int iterations = 0;  ///< QP iterations (both stages)
  double solve_time_us = 0.0;
};

/// The steady-state target calculator. Construct (allocates, validates) → solve(r) per sample
/// (real-time safe: noexcept, no allocation).
class SteadyStateTarget {
 public:
  /// Throws InvalidArgument / DimensionError naming the argument (Q_s not PD, λ outside (0,1],
  /// empty constraints, ...). The rank condition of theory.md C is checked here.
  SteadyStateTarget(const model::LinearModel& model, const Constraints& constraints,
                    const TargetSettings& settings = {},
                    const estimation::DisturbanceModel& disturbance = {});
  ~SteadyStateTarget();
  SteadyStateTarget(SteadyStateTarget&&) noexcept;
  SteadyStateTarget& operator=(SteadyStateTarget&&) noexcept;

  /// Eq. (5) for reference r (size p). Real-time safe. NaN or wrong size → InvalidInput.
  const TargetResult& solve(const VectorCRef& r) noexcept;
  /// Eq. (5) with the disturbance-corrected model (11): B_d d̂ in the steady-state equation and
  /// D_d d̂ in the output. d_hat has size n_d of the estimation::DisturbanceModel given at
  /// construction.
  const TargetResult& solve(const VectorCRef& r, const VectorCRef& d_hat) noexcept;
  const TargetResult& result() const noexcept;

  const SteadyStateParametrisation& parametrisation() const noexcept;
  /// Z_s (λZ or the custom set).
  const Constraints& steady_state_set() const noexcept;
  const TargetSettings& settings() const noexcept;
  /// Theory C rank condition, naming the outputs that cannot be set independently.
  const std::string& reachability_message() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackmpc::mpc
