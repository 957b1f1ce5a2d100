#include "trackmpc/model/structure.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::model {

namespace {

void check_pair(const Matrix& A, const Matrix& B, const char* a_name, const char* b_name,
                bool b_is_output) {
  if (A.rows() == 0 || A.rows() != A.cols()) {
    throw DimensionError(a_name, "expected a non-empty square (n x n) matrix, got " +
                                     shape_string(A.rows(), A.cols()));
  }
  const Index n = A.rows();
  if (b_is_output) {
    if (B.cols() != n) {
      throw DimensionError(b_name, "expected a px" + std::to_string(n) + " matrix with " +
                                       std::to_string(n) + " columns, got " +
                                       shape_string(B.rows(), B.cols()));
    }
  } else if (B.rows() != n) {
    throw DimensionError(b_name, "expected a " + std::to_string(n) + "xm matrix with " +
                                     std::to_string(n) + " rows, got " +
                                     shape_string(B.rows(), B.cols()));
  }
  check_finite(A, a_name);
  check_finite(B, b_name);
}

void check_tol(double tol) {
  if (!(tol >= 0.0) || !std::isfinite(tol)) {
    throw InvalidArgument("tol",
                          "expected a finite non-negative tolerance, got " + std::to_string(tol));
  }
}

// Orthonormal basis V (n x r) of the controllable subspace span[B, AB, A²B, ...], built one
// Krylov block at a time: each new block is projected off the current basis and its numerical
// range (SVD, singular values above tol·scale) is appended. Orthogonal operations only, so the
// rank decisions are well conditioned (the staircase form of Van Dooren 1981 / Paige 1981).
Matrix controllable_basis(const Matrix& A, const Matrix& B, double tol) {
  const Index n = A.rows();
  const double scale = std::max({1.0, A.norm(), B.norm()});
  Matrix V(n, 0);
  Matrix block = B;
  while (V.cols() < n && block.cols() > 0) {
    if (V.cols() > 0) block -= V * (V.transpose() * block);
    if (V.cols() > 0) block -= V * (V.transpose() * block);  // re-orthogonalise (twice is enough)
    Eigen::JacobiSVD<Matrix> svd(block, Eigen::ComputeThinU);
    Index r = 0;
    const auto& s = svd.singularValues();
    while (r < s.size() && s[r] > tol * scale) ++r;
    r = std::min(r, n - V.cols());
    if (r == 0) break;
    Matrix W(n, V.cols() + r);
    W << V, svd.matrixU().leftCols(r);
    V = std::move(W);
    block = A * V.rightCols(r);
  }
  return V;
}

}  // namespace

Eigen::VectorXcd uncontrollable_modes(const Matrix& A, const Matrix& B, double tol) {
  check_pair(A, B, "A", "B", false);
  check_tol(tol);
  const Index n = A.rows();
  const Matrix V = controllable_basis(A, B, tol);
  if (V.cols() == n) return Eigen::VectorXcd(0);
  // Complete V to an orthonormal basis [V, U]; the controllable subspace is A-invariant, so in
  // these coordinates A is block upper triangular and the uncontrollable modes are eig(UᵀAU).
  Eigen::HouseholderQR<Matrix> qr(V);
  const Matrix Qfull = qr.householderQ() * Matrix::Identity(n, n);
  const Matrix U = Qfull.rightCols(n - V.cols());
  const Matrix Auu = U.transpose() * A * U;
  return Eigen::EigenSolver<Matrix>(Auu, false).eigenvalues();
}

Eigen::VectorXcd unobservable_modes(const Matrix& A, const Matrix& C, double tol) {
  check_pair(A, C, "A", "C", true);
  return uncontrollable_modes(A.transpose(), C.transpose(), tol);
}

bool is_controllable(const Matrix& A, const Matrix& B, double tol) {
  return uncontrollable_modes(A, B, tol).size() == 0;
}

bool is_stabilizable(const Matrix& A, const Matrix& B, double tol) {
  const Eigen::VectorXcd modes = uncontrollable_modes(A, B, tol);
  for (Index i = 0; i < modes.size(); ++i) {
    if (std::abs(modes[i]) >= 1.0 - tol) return false;
  }
  return true;
}

bool is_observable(const Matrix& A, const Matrix& C, double tol) {
  return unobservable_modes(A, C, tol).size() == 0;
}

bool is_detectable(const Matrix& A, const Matrix& C, double tol) {
  const Eigen::VectorXcd modes = unobservable_modes(A, C, tol);
  for (Index i = 0; i < modes.size(); ++i) {
    if (std::abs(modes[i]) >= 1.0 - tol) return false;
  }
  return true;
}

Index numerical_rank(const Matrix& M, double tol) {
  check_finite(M, "M");
  check_tol(tol);
  if (M.size() == 0) return 0;
  Eigen::JacobiSVD<Matrix> svd(M);
  const auto& s = svd.singularValues();
  const double threshold = tol * std::max(1.0, s[0]);
  Index r = 0;
  while (r < s.size() && s[r] > threshold) ++r;
  return r;
}

Index steady_state_rank(const Matrix& A, const Matrix& B, const Matrix& C, const Matrix& D,
                        double tol) {
  check_pair(A, B, "A", "B", false);
  check_pair(A, C, "A", "C", true);
  const Index n = A.rows(), m = B.cols(), p = C.rows();
  Matrix Dm = D;
  if (Dm.size() == 0) {
    Dm = Matrix::Zero(p, m);
  } else {
    check_shape(Dm, p, m, "D");
    check_finite(Dm, "D");
  }
  Matrix M(n + p, n + m);
  M << Matrix::Identity(n, n) - A, -B, C, Dm;
  return numerical_rank(M, tol);
}

bool every_output_reachable(const Matrix& A, const Matrix& B, const Matrix& C, const Matrix& D,
                            double tol) {
  return steady_state_rank(A, B, C, D, tol) == A.rows() + C.rows();
}

}  // namespace trackmpc::model
