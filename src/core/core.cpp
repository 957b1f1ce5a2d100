#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <sstream>

#include "trackmpc/core.hpp"

namespace trackmpc {

const char* version() noexcept {
  return "0.1.0";
}

const char* to_string(Status status) noexcept {
  switch (status) {
    case Status::Ok: return "ok";
    case Status::Optimal: return "optimal";
    case Status::PrimalInfeasible: return "primal infeasible";
    case Status::DualInfeasible: return "dual infeasible";
    case Status::MaxIterations: return "max iterations";
    case Status::TimeLimit: return "time limit";
    case Status::NumericalFailure: return "numerical failure";
    case Status::InvalidInput: return "invalid input";
    case Status::NotSetUp: return "not set up";
    case Status::Singular: return "singular";
    case Status::Working: return "working";
  }
  return "unknown";
}

std::string shape_string(Index rows, Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

void check_shape(MatrixCRef M, Index rows, Index cols, const std::string& name) {
  if (M.rows() != rows || M.cols() != cols) {
    throw DimensionError(name, "expected a " + shape_string(rows, cols) + " matrix, got " +
                                   shape_string(M.rows(), M.cols()));
  }
}

void check_size(VectorCRef v, Index size, const std::string& name) {
  if (v.size() != size) {
    throw DimensionError(name, "expected a vector of size " + std::to_string(size) + ", got size " +
                                   std::to_string(v.size()));
  }
}

void check_square(MatrixCRef M, const std::string& name) {
  if (M.rows() != M.cols()) {
    throw DimensionError(name, "expected a square matrix, got " + shape_string(M.rows(), M.cols()));
  }
}

void check_finite(MatrixCRef M, const std::string& name) {
  for (Index j = 0; j < M.cols(); ++j) {
    for (Index i = 0; i < M.rows(); ++i) {
      if (!std::isfinite(M(i, j))) {
        std::ostringstream os;
        os << "expected finite entries, got " << M(i, j) << " at (" << i << ", " << j << ")";
        throw InvalidArgument(name, os.str());
      }
    }
  }
}

void check_symmetric(MatrixCRef M, const std::string& name, double tol) {
  check_square(M, name);
  check_finite(M, name);
  if (M.size() == 0) return;  // 0 x 0 is symmetric (maxCoeff() of nothing is undefined)
  const double scale = std::max(1.0, M.cwiseAbs().maxCoeff());
  const double asym = (M - M.transpose()).cwiseAbs().maxCoeff();
  if (asym > tol * scale) {
    std::ostringstream os;
    os << "expected a symmetric matrix, got max |M - M^T| = " << asym;
    throw InvalidArgument(name, os.str());
  }
}

void check_positive_definite(MatrixCRef M, const std::string& name) {
  check_symmetric(M, name);
  Eigen::LLT<Matrix> llt(M);
  if (llt.info() != Eigen::Success) {
    Eigen::SelfAdjointEigenSolver<Matrix> es(M, Eigen::EigenvaluesOnly);
    std::ostringstream os;
    os << "expected a positive definite matrix, smallest eigenvalue is "
       << (M.size() ? es.eigenvalues().minCoeff() : 0.0);
    throw InvalidArgument(name, os.str());
  }
}

namespace {
// A sufficient test for the eigenvalue condition of check_positive_semidefinite() at a
// fraction of the eigendecomposition's cost: true if the Cholesky factorisation of
// M + δI, δ = ½·tol·s, s = max(1, max |M_ii|), succeeds. Then M + δI + E = L̂L̂ᵀ is positive
// semidefinite with ‖E‖₂ ≤ n·γ_{n+1}·(s + δ) (Higham, "Accuracy and Stability of Numerical
// Algorithms", 2nd ed., Thm. 10.3, with (|L̂||L̂ᵀ|)_ij ≤ max_i (M + δI)_ii), so
// λ_min(M) ≥ −δ − ‖E‖₂ ≥ −tol·s ≥ −tol·max(1, max |λ|) (|M_ii| ≤ max |λ|) whenever
// n(n + 1)·eps ≤ ¼·tol, which the size test below ensures. False means "not proven": the
// caller decides with the eigenvalues, so the accepted set is the same up to this margin.
bool psd_by_shifted_cholesky(MatrixCRef M, double tol) {
  const Index n = M.rows();
  const double nn = static_cast<double>(n) * static_cast<double>(n + 1);
  if (!(nn * std::numeric_limits<double>::epsilon() <= 0.25 * tol)) return false;
  const double s = std::max(1.0, M.diagonal().cwiseAbs().maxCoeff());
  Matrix shifted = M;
  shifted.diagonal().array() += 0.5 * tol * s;
  Eigen::LLT<Eigen::Ref<Matrix>> llt(shifted);
  return llt.info() == Eigen::Success;
}
}  // namespace

void check_positive_semidefinite(MatrixCRef M, const std::string& name, double tol) {
  check_symmetric(M, name);
  if (M.size() == 0) return;
  if (psd_by_shifted_cholesky(M, tol)) return;
  Eigen::SelfAdjointEigenSolver<Matrix> es(M, Eigen::EigenvaluesOnly);
  const double lo = es.eigenvalues().minCoeff();
  const double scale = std::max(1.0, es.eigenvalues().cwiseAbs().maxCoeff());
  if (lo < -tol * scale) {
    std::ostringstream os;
    os << "expected a positive semidefinite matrix, smallest eigenvalue is " << lo;
    throw InvalidArgument(name, os.str());
  }
}

void check_positive(double value, const std::string& name) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    std::ostringstream os;
    os << "expected a finite positive number, got " << value;
    throw InvalidArgument(name, os.str());
  }
}

void check_bounds(VectorCRef lower, VectorCRef upper, const std::string& name) {
  if (lower.size() != upper.size()) {
    throw DimensionError(name, "lower and upper bounds differ in size (" +
                                   std::to_string(lower.size()) + " vs " +
                                   std::to_string(upper.size()) + ")");
  }
  for (Index i = 0; i < lower.size(); ++i) {
    if (std::isnan(lower[i]) || std::isnan(upper[i])) {
      throw InvalidArgument(name, "bound " + std::to_string(i) + " is NaN");
    }
    if (lower[i] > upper[i]) {
      std::ostringstream os;
      os << "expected lower <= upper, got lower[" << i << "] = " << lower[i] << " > upper[" << i
         << "] = " << upper[i];
      throw InvalidArgument(name, os.str());
    }
  }
}

}  // namespace trackmpc
