#pragma once
// Disturbance models for offset-free MPC: the seed's eq. (10), theory.md D.
//     x(k+1) = A x(k) + B u(k) + B_d d(k),   d(k+1) = d(k),   y(k) = C x(k) + D_d d(k).
// Set-up code (allocates, throws).
#include <vector>

#include "trackmpc/core/types.hpp"
#include "trackmpc/model/linear_model.hpp"

namespace trackmpc::estimation {

/// The disturbance model of (10)/(11), used by the estimators and by the MPC controllers:
/// the matrices B_d (n x n_d) and D_d (p x n_d) (D_d is C_d in Pannocchia–Rawlings) and an
/// optional bound |d_i| <= d_max_i. The estimators ignore d_max; the MPC controllers need it
/// (size n_d, finite, >= 0) for their invariant terminal set, which is computed for every d in
/// that box so that one set serves every estimate d̂ (mpc/terminal.hpp). An empty model
/// (n_d = 0) is the nominal model.
struct DisturbanceModel {
  Matrix Bd;  ///< n x n_d
  Matrix Dd;  ///< p x n_d
  Vector d_max =
      Vector();  ///< empty, or size n_d: the MPC terminal set holds for every |d| <= d_max
  Index nd() const noexcept { return Bd.cols(); }  ///< number of disturbance states n_d
};

/// The seed's default (Pannocchia & Rawlings 2003): a constant disturbance on each output,
/// B_d = 0, D_d = I_p. Fails the detectability test for plants with integrators in the output
/// directions (e.g. the seed's double integrator): use input_disturbance() there.
DisturbanceModel output_disturbance(const model::LinearModel& model);

/// Constant disturbances entering like the inputs listed in `input_columns` (0-based):
/// B_d = B[:, input_columns], D_d = 0. Throws InvalidArgument naming "input_columns" if it is
/// empty, has duplicates or an index outside [0, m).
DisturbanceModel input_disturbance(const model::LinearModel& model,
                                   std::vector<Index> input_columns);

/// The augmented model of theory.md D: Ã = [[A, B_d], [0, I]], B̃ = [B; 0], C̃ = [C, D_d].
struct AugmentedModel {
  Matrix A, B, C;
};
AugmentedModel augment(const model::LinearModel& model, const DisturbanceModel& disturbance);

/// Throws unless the augmented pair (Ã, C̃) is detectable (Pannocchia–Rawlings 2003 Lemma;
/// Maeder et al. 2009), i.e. unless all of
///   1. n_d ≤ p,
///   2. (A, C) is detectable,
///   3. rank [[A − I, B_d], [C, D_d]] = n + n_d
/// hold. The InvalidArgument names "disturbance" (or "model" for 2), says which condition failed
/// with the numbers, and what to use instead. Also checks the shapes of B_d and D_d.
void check_detectable(const model::LinearModel& model, const DisturbanceModel& disturbance);

}  // namespace trackmpc::estimation
