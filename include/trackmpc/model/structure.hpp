#pragma once
// Structural tests: controllability / stabilisability (PBH), observability / detectability,
// and the steady-state rank condition of theory.md C. Set-up code (allocates, may throw).
#include "trackmpc/core/types.hpp"

#include <Eigen/Core>

namespace trackmpc::model {

/// The uncontrollable modes of (A, B): the eigenvalues λ for which rank [A − λI, B] < n (PBH),
/// with multiplicity. They are computed as the eigenvalues of A restricted to the orthogonal
/// complement of the controllable subspace, which is built by an orthogonal staircase
/// (Krylov) iteration with SVD rank decisions at relative tolerance `tol`. This is equivalent
/// to the PBH test but does not evaluate a rank at numerically computed eigenvalues, which is
/// unreliable for repeated eigenvalues (a Jordan block of size k moves them by eps^(1/k)).
Eigen::VectorXcd uncontrollable_modes(const Matrix& A, const Matrix& B, double tol = 1e-9);

/// The unobservable modes of (A, C) (the uncontrollable modes of (Aᵀ, Cᵀ), by duality).
Eigen::VectorXcd unobservable_modes(const Matrix& A, const Matrix& C, double tol = 1e-9);

/// PBH: rank [A − λI, B] = n for every eigenvalue λ of A.
bool is_controllable(const Matrix& A, const Matrix& B, double tol = 1e-9);
/// PBH: rank [A − λI, B] = n for every eigenvalue with |λ| ≥ 1 (discrete time): every
/// uncontrollable mode lies strictly inside the unit circle (|λ| < 1 − tol).
bool is_stabilizable(const Matrix& A, const Matrix& B, double tol = 1e-9);
/// PBH: rank [A − λI; C] = n for every eigenvalue λ of A.
bool is_observable(const Matrix& A, const Matrix& C, double tol = 1e-9);
/// PBH: rank [A − λI; C] = n for every eigenvalue with |λ| ≥ 1.
bool is_detectable(const Matrix& A, const Matrix& C, double tol = 1e-9);

/// Numerical rank of M: the number of singular values above tol · max(1, σ_max).
Index numerical_rank(const Matrix& M, double tol = 1e-9);

/// rank [I − A, −B; C, D] (theory.md C; Rawlings–Mayne–Diehl Lemma 1.14). An empty D (the
/// default) means D = 0, which is the matrix of the seed's target problem (5).
Index steady_state_rank(const Matrix& A, const Matrix& B, const Matrix& C,
                        const Matrix& D = Matrix(), double tol = 1e-9);

/// True iff every output value y_s has a steady state: steady_state_rank(...) == n + p.
bool every_output_reachable(const Matrix& A, const Matrix& B, const Matrix& C,
                            const Matrix& D = Matrix(), double tol = 1e-9);

}  // namespace trackmpc::model
