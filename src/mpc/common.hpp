#pragma once
// Private helpers shared by TrackingMpc and MpcForTracking.
#include <vector>

#include "trackmpc/core/types.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"

namespace trackmpc::mpc::detail {

/// Inequality and equality rows G v <= h, G_eq v = h_eq over v = (x, u(0..N−1), extra).
struct LiftedRows {
  Matrix G, G_eq;
  Vector h, h_eq;
  void append(const Matrix& rows, const Vector& rhs);
  void append_eq(const Matrix& rows, const Vector& rhs);
};

/// The stage constraints (x(j), u(j)) ∈ Z for j = 0..N−1 and x(N) ∈ X (the state box) of the
/// predictions x(j+1) = A x(j) + B u(j) + w (w = B_d d̂), over v = (x, U, extra) with
/// `n_extra` trailing columns. Also returns the terminal prediction x(N) = Phi_N x + Gam_N U + c_N.
LiftedRows stage_rows(const model::LinearModel& model, const Constraints& z, Index N,
                      const Vector& w, Index n_extra, Matrix& Phi_N, Matrix& Gam_N, Vector& c_N);

/// Throws unless M is a symmetric positive definite n x n matrix (argument `name`).
void check_weight(const Matrix& M, Index n, const char* name, bool definite = true);

/// Clamp u into [lo, hi] in place (real-time safe).
void clamp(VectorRef u, const Vector& lo, const Vector& hi) noexcept;

}  // namespace trackmpc::mpc::detail
