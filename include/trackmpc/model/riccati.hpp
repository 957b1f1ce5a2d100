#pragma once
// Discrete algebraic Riccati and Lyapunov equations, LQR, Schur stability. Set-up code.
#include <Eigen/Core>

#include "trackmpc/core/types.hpp"

namespace trackmpc::model {

/// The infinite-horizon LQR for x+ = A x + B u with stage cost xᵀQx + uᵀRu.
struct LqrResult {
  Matrix K;  ///< m x n gain with the convention u = K x, so A + B K is Schur (theory.md A.2)
  Matrix P;  ///< n x n stabilising solution of the DARE; xᵀPx is the optimal cost-to-go
  Eigen::VectorXcd closed_loop_eigenvalues;  ///< eig(A + B K)
};

/// LQR gain and Riccati solution. Q must be symmetric positive semidefinite, R symmetric
/// positive definite. Throws InvalidArgument naming "(A, B)" if the pair is not stabilisable
/// (and listing the offending modes), naming "Q" if (Q, A) has an unobservable mode on the unit
/// circle (no stabilising solution then exists), NumericalError if the DARE fails or A + BK is
/// not Schur. The result is checked (DARE residual, closed-loop spectrum) before it is returned.
LqrResult lqr(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R);

/// The stabilising solution P of the discrete algebraic Riccati equation
///     AᵀPA − P − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q = 0.
/// Method: the structure-preserving doubling algorithm (Chu, Fan, Lin, Wang 2004; quadratic
/// convergence, no inverse of A needed) followed by up to three Newton–Hewer refinement steps
/// (each a Lyapunov solve), kept only while they reduce the residual. Throws as lqr() does;
/// NumericalError if the relative residual (dare_residual) exceeds 1e-8.
Matrix solve_dare(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R);

/// ‖AᵀPA − P − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q‖_F / max(1, ‖AᵀPA‖_F + ‖P‖_F + ‖Q‖_F): the relative
/// residual of a DARE candidate P (no validation beyond shapes).
double dare_residual(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                     const Matrix& P);

/// The solution P of the discrete Lyapunov (Stein) equation AᵀPA − P + Q = 0 (theory.md A.2
/// with A := A + BK and Q := Q + KᵀRK). Bartels–Stewart style: complex Schur form of A, then a
/// triangular column sweep, O(n³). Any square Q is accepted; a symmetric Q gives a symmetric P
/// (symmetrised on return). Throws InvalidArgument naming "A" unless A is Schur (spectral
/// radius < 1), which makes the solution unique.
Matrix solve_discrete_lyapunov(const Matrix& A, const Matrix& Q);

/// True iff every eigenvalue of A has modulus < 1 − margin.
bool is_schur(const Matrix& A, double margin = 0.0);

/// max |λ_i(A)|.
double spectral_radius(const Matrix& A);

}  // namespace trackmpc::model
