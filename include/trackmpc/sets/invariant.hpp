#pragma once
// Maximal admissible (positively) invariant sets of x⁺ = A_cl x (theory.md A.2; Gilbert & Tan,
// IEEE TAC 36(9) 1991): O_∞ = { x : A_cl^k x ∈ X for all k ≥ 0 }. Used for the terminal sets
// X_f(r) = x_r ⊕ O_∞ of the standard tracking MPC and, on the extended state w = (x, θ), for the
// invariant set for tracking Γ = O^w_{∞,λ} of Limon et al. (2008).
#include "trackmpc/core/types.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::sets {

struct InvariantSetResult {
  Polyhedron set;      ///< O_∞ after redundancy removal (unit-norm rows)
  int iterations = 0;  ///< t*: O_∞ = O_{t*}; 0 when X itself is invariant
};

/// Gilbert–Tan iteration (theory.md A.2): O_0 = X; at step t one LP per row i of X = {F x ≤ g}
/// gives v_i = max { F_i A^{t+1} x : x ∈ O_t }; if v_i ≤ g_i + tol for every i, O_∞ = O_t and
/// t* = t, else the violated rows F_i A^{t+1} x ≤ g_i are appended (the others are implied by
/// O_t). X's rows are normalised to unit norm first, so tol is in the units of x along X's
/// facet normals; equalities of X enter as pairs of inequalities. The result goes through
/// Polyhedron::remove_redundant(tol).
///
/// Throws DimensionError (A_cl not square, or not of X's dimension), InvalidArgument (non-finite
/// A_cl, max_iterations < 0, tol <= 0), InfeasibleError (X empty, or O_∞ empty: this happens
/// when X does not contain a point whose whole trajectory stays in X, e.g. 0 ∉ X for a Schur
/// A_cl), NumericalError when t reaches max_iterations without convergence ("not finitely
/// determined"; for A_cl with eigenvalues on the unit circle, tighten the constraints with
/// λ < 1 as in theory.md A.2) or an LP fails. An unbounded X is accepted when the iteration makes
/// O_t bounded (observable (A_cl, F)); otherwise the cap is reached and the message says so.
InvariantSetResult maximal_invariant_set(MatrixCRef A_cl, const Polyhedron& X,
                                         int max_iterations = 200, double tol = 1e-9);

/// True if A_cl P ⊆ P up to tol: for each row, max { H_i A_cl x : x ∈ P } ≤ h_i + tol·‖H_i‖
/// (and equalities stay satisfied). One LP per facet. An empty P is invariant.
bool is_invariant(MatrixCRef A_cl, const Polyhedron& P, double tol = 1e-7);

}  // namespace trackmpc::sets
