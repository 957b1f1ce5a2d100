#include "mpc/common.hpp"

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::mpc::detail {

void LiftedRows::append(const Matrix& rows, const Vector& rhs) {
  const Index cols = rows.cols();
  Matrix G2(G.rows() + rows.rows(), cols);
  if (G.rows() > 0) G2.topRows(G.rows()) = G;
  G2.bottomRows(rows.rows()) = rows;
  Vector h2(h.size() + rhs.size());
  h2 << h, rhs;
  G = std::move(G2);
  h = std::move(h2);
}

void LiftedRows::append_eq(const Matrix& rows, const Vector& rhs) {
  const Index cols = rows.cols();
  Matrix G2(G_eq.rows() + rows.rows(), cols);
  if (G_eq.rows() > 0) G2.topRows(G_eq.rows()) = G_eq;
  G2.bottomRows(rows.rows()) = rows;
  Vector h2(h_eq.size() + rhs.size());
  h2 << h_eq, rhs;
  G_eq = std::move(G2);
  h_eq = std::move(h2);
}

LiftedRows stage_rows(const model::LinearModel& model, const Constraints& z, Index N,
                      const Vector& w, Index n_extra, Matrix& Phi, Matrix& Gam, Vector& c) {
  const Index n = model.n(), m = model.m();
  const Index nv = n + N * m + n_extra;
  LiftedRows out;
  out.G = Matrix(0, nv);
  out.h = Vector(0);
  out.G_eq = Matrix(0, nv);
  out.h_eq = Vector(0);
  Matrix Hz;
  Vector hz;
  z.stacked(Hz, hz);
  const Matrix Hx = Hz.leftCols(n), Hu = Hz.rightCols(m);
  Phi = Matrix::Identity(n, n);
  Gam = Matrix::Zero(n, N * m);
  c = Vector::Zero(n);
  for (Index j = 0; j <= N; ++j) {
    Matrix X = Matrix::Zero(n, nv);  // x(j) = X v + c
    X.leftCols(n) = Phi;
    X.middleCols(n, N * m) = Gam;
    if (j < N) {
      Matrix U = Matrix::Zero(m, nv);
      U.block(0, n + j * m, m, m).setIdentity();
      out.append(Hx * X + Hu * U, hz - Hx * c);
      Phi = model.A() * Phi;
      Gam = model.A() * Gam;
      Gam.block(0, j * m, n, m) += model.B();
      c = model.A() * c + w;
    } else {
      // x(N) ∈ X: the state rows of the box (implied by any terminal set inside X).
      Matrix Sx(2 * n, n);
      Sx << Matrix::Identity(n, n), -Matrix::Identity(n, n);
      Vector sx(2 * n);
      sx << z.x_max, -z.x_min;
      out.append(Sx * X, sx - Sx * c);
    }
  }
  return out;
}

void check_weight(const Matrix& M, Index n, const char* name, bool definite) {
  check_shape(M, n, n, name);
  check_finite(M, name);
  if (definite) {
    check_positive_definite(M, name);
  } else {
    check_positive_semidefinite(M, name);
  }
}

void clamp(VectorRef u, const Vector& lo, const Vector& hi) noexcept {
  for (Index i = 0; i < u.size(); ++i) u(i) = std::min(std::max(u(i), lo(i)), hi(i));
}

}  // namespace trackmpc::mpc::detail
