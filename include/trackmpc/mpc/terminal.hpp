#pragma once
// Terminal ingredients (theory.md A.2, B.4): the terminal law u = K(x − x_s) + u_s, the terminal
// cost ‖x − x_s‖²_P, the invariant set for tracking Γ = O^w_{∞,λ} on the extended state
// w = (x, θ[, d]) (Limon et al. 2008; Gilbert & Tan 1991) and the standard terminal set
// X_f(r) = x_r ⊕ O_∞(r). Set-up code (allocates, solves LPs, throws).
#include <memory>

#include "trackmpc/core/types.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/steady_state.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc {

/// Γ and the data it was built from. With a disturbance model (n_d > 0) the extended state is
/// w = (x, θ, d) with d constant and |d_i| <= d_max_i, so the set serves every estimate d̂ in
/// that box (the disturbance-corrected prediction model (11)); without one, w = (x, θ).
struct InvariantSetForTracking {
  Matrix K;            ///< m x n terminal gain (u = K(x − x_s) + u_s), A + BK Schur
  Matrix L;            ///< m x n_θ: u = Kx + Lθ + L_d d, L = [−K  I] M_θ (theory.md A.2)
  Matrix L_d;          ///< m x n_d: G_u − K G_x
  Matrix A_w;          ///< extended closed loop [[A+BK, BL, BL_d + B_d], [0, I, 0], [0, 0, I]]
  sets::Polyhedron W;  ///< W_λ = {(x,Kx+Lθ+L_d d) ∈ Z, M_θθ + G_d d ∈ λZ, |d| <= d_max}
  sets::Polyhedron gamma;  ///< Γ = O^w_{∞,λ} (irredundant, unit-norm rows)
  int iterations = 0;      ///< Gilbert–Tan t*
  double lambda = 0.99;
  Index n = 0, n_theta = 0, n_d = 0;
  /// Rows of Γ split by variable: F_x x + F_θ θ + F_d d <= g.
  Matrix F_x, F_theta, F_d;
  Vector g;
};

/// Γ = O^w_{∞,λ} by the Gilbert–Tan iteration (sets::maximal_invariant_set on A_w and W_λ).
/// Throws NumericalError if it is not finitely determined within `max_iterations`.
InvariantSetForTracking invariant_set_for_tracking(
    const model::LinearModel& model, const SteadyStateParametrisation& param,
    const Constraints& constraints, const Matrix& K, double lambda,
    const estimation::DisturbanceModel& disturbance = {}, int max_iterations = 200);

/// The data Γ is computed from (K, L, L_d, A_w, W_λ, sizes), without the Gilbert–Tan run (cheap).
InvariantSetForTracking invariant_set_data(const model::LinearModel& model,
                                           const SteadyStateParametrisation& param,
                                           const Constraints& constraints, const Matrix& K,
                                           double lambda,
                                           const estimation::DisturbanceModel& disturbance = {});

/// A controller's Γ: `given` (an immutable set shared by several controllers, e.g. one per
/// horizon or per setpoint, so Γ is computed once) after checking that it was built from the same
/// A_w and W_λ (else InvalidArgument naming `name`), or a new one when `given` is empty.
std::shared_ptr<const InvariantSetForTracking> reuse_or_build_invariant_set(
    const std::shared_ptr<const InvariantSetForTracking>& given, const model::LinearModel& model,
    const SteadyStateParametrisation& param, const Constraints& constraints, const Matrix& K,
    double lambda, const estimation::DisturbanceModel& disturbance, int max_iterations,
    const char* name);

/// The standard terminal set of the seed's eq. (6d), computed directly in the error coordinates
/// e = x − x_r: O_∞(r) = maximal invariant set of e⁺ = (A+BK)e under (e + x_r, Ke + u_r) ∈ Z,
/// returned translated, X_f(r) = x_r ⊕ O_∞(r) (in x coordinates, irredundant). Set-up code.
sets::Polyhedron standard_terminal_set(const model::LinearModel& model,
                                       const Constraints& constraints, const Matrix& K,
                                       const Vector& x_r, const Vector& u_r,
                                       int max_iterations = 200);

}  // namespace trackmpc::mpc
