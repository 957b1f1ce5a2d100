#include "trackmpc/model/riccati.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/model/structure.hpp"

namespace trackmpc::model {

namespace {

void check_square_nonempty(const Matrix& A, const std::string& name) {
  if (A.rows() == 0 || A.rows() != A.cols()) {
    throw DimensionError(name, "expected a non-empty square (n x n) matrix, got " +
                                   shape_string(A.rows(), A.cols()));
  }
  check_finite(A, name);
}

std::string list_modes(const Eigen::VectorXcd& modes) {
  std::ostringstream os;
  os.precision(6);
  for (Index i = 0; i < modes.size(); ++i) {
    if (i) os << ", ";
    os << modes[i].real();
    if (modes[i].imag() != 0.0)
      os << (modes[i].imag() > 0 ? "+" : "-") << std::abs(modes[i].imag()) << "i";
    os << " (|λ| = " << std::abs(modes[i]) << ")";
  }
  return os.str();
}

// Validates the data of a DARE / LQR problem and the existence of a stabilising solution:
// (A, B) stabilisable and no unobservable mode of (Q, A) on the unit circle (for Q ⪰ 0 these two
// conditions are necessary and sufficient; e.g. Bitmead & Gevers 1991, or Lancaster & Rodman).
void check_dare_data(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R) {
  check_square_nonempty(A, "A");
  const Index n = A.rows();
  if (B.rows() != n || B.cols() == 0) {
    throw DimensionError("B", "expected a " + std::to_string(n) + "xm matrix with " +
                                  std::to_string(n) + " rows, got " +
                                  shape_string(B.rows(), B.cols()));
  }
  check_finite(B, "B");
  const Index m = B.cols();
  check_shape(Q, n, n, "Q");
  check_shape(R, m, m, "R");
  check_positive_semidefinite(Q, "Q");
  check_positive_definite(R, "R");

  Eigen::VectorXcd bad(0);
  const Eigen::VectorXcd unc = uncontrollable_modes(A, B);
  for (Index i = 0; i < unc.size(); ++i) {
    if (std::abs(unc[i]) >= 1.0 - 1e-9) {
      bad.conservativeResize(bad.size() + 1);
      bad[bad.size() - 1] = unc[i];
    }
  }
  if (bad.size() > 0) {
    throw InvalidArgument("(A, B)",
                          "the pair is not stabilisable: uncontrollable mode(s) on or outside the "
                          "unit circle (PBH: rank [A - λI, B] < n at λ = " +
                              list_modes(bad) +
                              "); no input can move them, so no stabilising gain exists");
  }
  const Eigen::VectorXcd unobs = unobservable_modes(A, Q);
  bad.resize(0);
  for (Index i = 0; i < unobs.size(); ++i) {
    if (std::abs(std::abs(unobs[i]) - 1.0) < 1e-8) {
      bad.conservativeResize(bad.size() + 1);
      bad[bad.size() - 1] = unobs[i];
    }
  }
  if (bad.size() > 0) {
    throw InvalidArgument(
        "Q", "(Q, A) has unobservable mode(s) on the unit circle at λ = " + list_modes(bad) +
                 ": the cost does not see them, so the DARE has no stabilising "
                 "solution; put weight on those states in Q");
  }
}

// Gain K = −(R + BᵀPB)⁻¹BᵀPA (u = Kx convention).
Matrix gain(const Matrix& A, const Matrix& B, const Matrix& R, const Matrix& P) {
  const Matrix PB = P * B;
  const Matrix S = R + B.transpose() * PB;
  return -S.ldlt().solve(PB.transpose() * A);
}

Matrix symmetrise(const Matrix& M) {
  return 0.5 * (M + M.transpose());
}

// Structure-preserving doubling algorithm, SDA-1 (Chu, Fan, Lin, Wang, J. Phys. A 2004;
// Huang, Li, Lin, "Structure-Preserving Doubling Algorithms for Nonlinear Matrix Equations",
// SIAM 2018, ch. 3). With G = BR⁻¹Bᵀ and H = Q it iterates
//   A⁺ = A W⁻¹ A,  G⁺ = G + A W⁻¹ G Aᵀ,  H⁺ = H + Aᵀ H W⁻¹ A,  W = I + G H,
// and H_k → P quadratically, the error shrinking like ρ(A+BK)^(2^k). W is invertible because
// GH has non-negative real eigenvalues (G, H ⪰ 0).
Matrix doubling(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R) {
  const Index n = A.rows();
  Matrix Ak = A;
  Matrix Gk = symmetrise(B * R.ldlt().solve(B.transpose()));
  Matrix Hk = Q;
  const Matrix I = Matrix::Identity(n, n);
  for (int it = 0; it < 80; ++it) {
    Eigen::PartialPivLU<Matrix> W(I + Gk * Hk);
    const Matrix Y1 = W.solve(Ak);
    const Matrix Y2 = W.solve(Gk);
    const Matrix H_next = symmetrise(Hk + Ak.transpose() * Hk * Y1);
    Gk = symmetrise(Gk + Ak * Y2 * Ak.transpose());
    Ak = Ak * Y1;
    if (!H_next.allFinite() || !Gk.allFinite() || !Ak.allFinite()) break;
    const double change = (H_next - Hk).norm();
    Hk = H_next;
    if (change <= 1e-15 * std::max(1.0, Hk.norm())) return Hk;
  }
  throw NumericalError(
      "solve_dare: the doubling iteration did not converge (is the closed loop nearly on the "
      "unit circle, or the data badly scaled?)");
}

}  // namespace

double dare_residual(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                     const Matrix& P) {
  const Matrix PA = P * A;
  const Matrix AtPA = A.transpose() * PA;
  const Matrix BtPA = B.transpose() * PA;
  const Matrix S = R + B.transpose() * P * B;
  const Matrix Res = AtPA - P - BtPA.transpose() * S.ldlt().solve(BtPA) + Q;
  const double scale = std::max(1.0, AtPA.norm() + P.norm() + Q.norm());
  return Res.norm() / scale;
}

Matrix solve_dare(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R) {
  check_dare_data(A, B, Q, R);
  Matrix P = doubling(A, B, Q, R);
  double res = dare_residual(A, B, Q, R, P);
  // Newton–Hewer refinement (Hewer, IEEE TAC 1971): P⁺ solves the Lyapunov equation of the
  // closed loop under the gain of P. Quadratically convergent from a stabilising P; kept only
  // while it lowers the residual, so it can never make the answer worse.
  for (int it = 0; it < 3 && res > 1e-15; ++it) {
    const Matrix K = gain(A, B, R, P);
    const Matrix Acl = A + B * K;
    if (!is_schur(Acl)) break;
    const Matrix P_next = solve_discrete_lyapunov(Acl, Q + K.transpose() * R * K);
    const double res_next = dare_residual(A, B, Q, R, P_next);
    if (!(res_next < res)) break;
    P = P_next;
    res = res_next;
  }
  if (!(res <= 1e-8)) {
    std::ostringstream os;
    os << "solve_dare: the Riccati residual " << res << " exceeds 1e-8 (relative)";
    throw NumericalError(os.str());
  }
  return P;
}

LqrResult lqr(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R) {
  LqrResult result;
  result.P = solve_dare(A, B, Q, R);
  result.K = gain(A, B, R, result.P);
  const Matrix Acl = A + B * result.K;
  result.closed_loop_eigenvalues = Eigen::EigenSolver<Matrix>(Acl, false).eigenvalues();
  const double rho = result.closed_loop_eigenvalues.cwiseAbs().maxCoeff();
  if (!(rho < 1.0)) {
    std::ostringstream os;
    os << "lqr: A + BK is not Schur (spectral radius " << rho << "); the DARE solution is not "
       << "the stabilising one";
    throw NumericalError(os.str());
  }
  return result;
}

Matrix solve_discrete_lyapunov(const Matrix& A, const Matrix& Q) {
  check_square_nonempty(A, "A");
  const Index n = A.rows();
  check_shape(Q, n, n, "Q");
  check_finite(Q, "Q");
  // A = U T Uᴴ (complex Schur) turns AᵀPA − P + Q = 0 into Tᴴ X T − X + Q̃ = 0 with X = UᴴPU,
  // Q̃ = UᴴQU. Column j of X solves the lower-triangular system
  //   (T_jj Tᴴ − I) x_j = −q̃_j − Tᴴ Σ_{l<j} x_l T_lj,
  // whose diagonal T_jj·conj(T_ii) − 1 is nonzero because |λ_i λ_j| < 1 (Bartels–Stewart 1972;
  // Kitagawa 1977 for the Stein equation).
  Eigen::ComplexSchur<Matrix> schur(A);
  if (schur.info() != Eigen::Success) {
    throw NumericalError("solve_discrete_lyapunov: the Schur decomposition of A failed");
  }
  const Eigen::MatrixXcd& T = schur.matrixT();
  const Eigen::MatrixXcd& U = schur.matrixU();
  const double rho = T.diagonal().cwiseAbs().maxCoeff();
  if (!(rho < 1.0)) {
    std::ostringstream os;
    os << "expected a Schur stable matrix (spectral radius < 1) so that A'PA - P + Q = 0 has a "
          "unique solution, got spectral radius "
       << rho;
    throw InvalidArgument("A", os.str());
  }
  const Eigen::MatrixXcd Qt = U.adjoint() * Q.cast<std::complex<double>>() * U;
  const Eigen::MatrixXcd Th = T.adjoint();
  Eigen::MatrixXcd X(n, n);
  Eigen::VectorXcd w(n), rhs(n);
  for (Index j = 0; j < n; ++j) {
    if (j > 0) {
      w.noalias() = X.leftCols(j) * T.col(j).head(j);
      rhs.noalias() = -Qt.col(j) - Th * w;
    } else {
      rhs = -Qt.col(j);
    }
    Eigen::MatrixXcd L = T(j, j) * Th;
    L.diagonal().array() -= 1.0;
    X.col(j) = L.triangularView<Eigen::Lower>().solve(rhs);
  }
  Matrix P = (U * X * U.adjoint()).real();
  const double qscale = std::max(1.0, Q.cwiseAbs().maxCoeff());
  if ((Q - Q.transpose()).cwiseAbs().maxCoeff() <= 1e-14 * qscale) P = symmetrise(P);
  return P;
}

double spectral_radius(const Matrix& A) {
  if (A.rows() != A.cols()) {
    throw DimensionError("A", "expected a square matrix, got " + shape_string(A.rows(), A.cols()));
  }
  check_finite(A, "A");
  if (A.size() == 0) return 0.0;
  return Eigen::EigenSolver<Matrix>(A, false).eigenvalues().cwiseAbs().maxCoeff();
}

bool is_schur(const Matrix& A, double margin) {
  if (!std::isfinite(margin)) throw InvalidArgument("margin", "expected a finite number");
  return spectral_radius(A) < 1.0 - margin;
}

}  // namespace trackmpc::model
