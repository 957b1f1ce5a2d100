#pragma once
// The steady states of x+ = Ax + Bu (+ B_d d), y = Cx + Du (+ D_d d), parametrised as in
// theory.md A.1 (Limon et al. 2008): (x_s, u_s) = M_θ θ + G_d d,  y_s = N_θ θ + N_d d.
// Set-up code (allocates, throws).
#include <string>
#include <vector>

#include "trackmpc/core/types.hpp"
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/model/linear_model.hpp"

namespace trackmpc::mpc {

/// M_θ spans ker[A−I, B] (right singular vectors of zero singular values; theory.md A.1):
/// every steady state is (x_s, u_s) = M_θ θ (+ G_d d under a disturbance), y_s = N_θ θ (+ N_d d)
/// with N_θ = [C D] M_θ. Also carries the structural facts of theory.md C.
class SteadyStateParametrisation {
 public:
  /// Throws InvalidArgument naming "disturbance.Bd" if some B_d column has no steady state
  /// (B_d d is not in the range of [A−I, B]), DimensionError for wrong shapes.
  explicit SteadyStateParametrisation(const model::LinearModel& model,
                                      const estimation::DisturbanceModel& disturbance = {},
                                      double tol = 1e-9);

  Index n() const { return n_; }
  Index m() const { return m_; }
  Index p() const { return p_; }
  Index n_d() const { return G_d_.cols(); }
  Index n_theta() const { return M_theta_.cols(); }  ///< n + m − rank[A−I, B]

  const Matrix& M_theta() const { return M_theta_; }  ///< (n+m) x n_θ, orthonormal columns
  const Matrix& M_x() const { return M_x_; }          ///< first n rows of M_θ
  const Matrix& M_u() const { return M_u_; }          ///< last m rows of M_θ
  const Matrix& N_theta() const { return N_theta_; }  ///< p x n_θ: y_s = N_θ θ
  /// (n+m) x n_d: the minimum-norm steady state (x_s,u_s) for a unit disturbance, i.e.
  /// [A−I, B] G_d = −B_d. Zero columns when n_d = 0.
  const Matrix& G_d() const { return G_d_; }
  const Matrix& G_x() const { return G_x_; }
  const Matrix& G_u() const { return G_u_; }
  const Matrix& N_d() const { return N_d_; }  ///< p x n_d: [C D] G_d + D_d

  /// rank[A−I, B].
  Index rank_dynamics() const { return rank_dyn_; }
  /// rank[I−A, −B; C, D] (theory.md C, Rawlings–Mayne–Diehl Lemma 1.14).
  Index steady_state_rank() const { return rank_ss_; }
  /// True when every output value has a steady state (steady_state_rank() == n + p).
  bool every_output_reachable() const { return unreachable_.empty(); }
  /// Outputs i for which some combination wᵀy with w_i ≠ 0 is pinned to a fixed value at every
  /// steady state, so y_i cannot be set freely (empty when the rank condition holds).
  const std::vector<Index>& constrained_outputs() const { return unreachable_; }
  /// A one-line explanation of the rank condition, naming the constrained outputs.
  const std::string& reachability_message() const { return message_; }

  /// θ for a given steady state (least squares, M_θ has orthonormal columns).
  Vector theta_of(const Vector& x_s, const Vector& u_s) const;

 private:
  Index n_, m_, p_;
  Matrix M_theta_, M_x_, M_u_, N_theta_, G_d_, G_x_, G_u_, N_d_;
  Index rank_dyn_ = 0, rank_ss_ = 0;
  std::vector<Index> unreachable_;
  std::string message_;
};

}  // namespace trackmpc::mpc
