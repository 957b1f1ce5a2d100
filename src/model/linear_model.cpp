#include "trackmpc/model/linear_model.hpp"

#include <cmath>
#include <sstream>
#include <unsupported/Eigen/MatrixFunctions>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::model {

namespace {

// "B: expected a 2xm matrix with 2 rows, got 3x1": the free dimension is named by its letter.
void check_rows(const Matrix& M, Index rows, const char* cols_name, const std::string& name) {
  const std::string expected =
      "expected a " + std::to_string(rows) + "x" + cols_name + " matrix with ";
  if (M.rows() != rows) {
    throw DimensionError(
        name, expected + std::to_string(rows) + " rows, got " + shape_string(M.rows(), M.cols()));
  }
  if (M.cols() == 0) {
    throw DimensionError(name,
                         expected + "at least 1 column, got " + shape_string(M.rows(), M.cols()));
  }
}

void check_cols(const Matrix& M, Index cols, const char* rows_name, const std::string& name) {
  const std::string expected =
      std::string("expected a ") + rows_name + "x" + std::to_string(cols) + " matrix with ";
  if (M.cols() != cols) {
    throw DimensionError(name, expected + std::to_string(cols) + " columns, got " +
                                   shape_string(M.rows(), M.cols()));
  }
  if (M.rows() == 0) {
    throw DimensionError(name,
                         expected + "at least 1 row, got " + shape_string(M.rows(), M.cols()));
  }
}

void check_state_matrix(const Matrix& A, const std::string& name) {
  if (A.rows() == 0 || A.rows() != A.cols()) {
    throw DimensionError(name, "expected a non-empty square (n x n) matrix, got " +
                                   shape_string(A.rows(), A.cols()));
  }
}

// Entries beyond 1e100 are rejected as such: squared in the Riccati equation, the condensed QP
// and the rank tests, they overflow or swamp every other entry, and the failure would otherwise
// surface as a misleading diagnosis (e.g. "not stabilisable" for A = diag(1e200, 1)).
constexpr double kMaxModelEntry = 1e100;

void check_moderate(const Matrix& M, const char* name) {
  for (Index j = 0; j < M.cols(); ++j) {
    for (Index i = 0; i < M.rows(); ++i) {
      if (std::abs(M(i, j)) > kMaxModelEntry) {
        std::ostringstream os;
        os << "entry " << M(i, j) << " at (" << i << ", " << j
           << ") is too large: expected |entries| <= 1e100 (squares of the model's entries "
              "overflow double in the Riccati equation and the QP); rescale the model's units";
        throw InvalidArgument(name, os.str());
      }
    }
  }
}

}  // namespace

LinearModel::LinearModel(Matrix A, Matrix B, Matrix C, Matrix D, double sample_time)
    : A_(std::move(A)),
      B_(std::move(B)),
      C_(std::move(C)),
      D_(std::move(D)),
      sample_time_(sample_time) {
  check_state_matrix(A_, "A");
  const Index n = A_.rows();
  check_rows(B_, n, "m", "B");
  check_cols(C_, n, "p", "C");
  if (D_.size() == 0) {
    D_ = Matrix::Zero(C_.rows(), B_.cols());
  } else {
    check_shape(D_, C_.rows(), B_.cols(), "D");
  }
  check_finite(A_, "A");
  check_finite(B_, "B");
  check_finite(C_, "C");
  check_finite(D_, "D");
  check_moderate(A_, "A");
  check_moderate(B_, "B");
  check_moderate(C_, "C");
  check_moderate(D_, "D");
  check_positive(sample_time_, "sample_time");
}

LinearModel LinearModel::from_continuous(const Matrix& Ac, const Matrix& Bc, const Matrix& C,
                                         const Matrix& D, double sample_time) {
  auto [A, B] = discretize_zoh(Ac, Bc, sample_time);
  return LinearModel(std::move(A), std::move(B), C, D, sample_time);
}

std::pair<Matrix, Matrix> discretize_zoh(const Matrix& Ac, const Matrix& Bc, double dt) {
  check_state_matrix(Ac, "Ac");
  const Index n = Ac.rows();
  check_rows(Bc, n, "m", "Bc");
  check_finite(Ac, "Ac");
  check_finite(Bc, "Bc");
  check_positive(dt, "dt");
  const Index m = Bc.cols();
  // exp([[Ac, Bc], [0, 0]] dt) = [[Ad, Bd], [0, I]] with Bd = ∫_0^dt e^{Ac s} ds Bc (Van Loan
  // 1978).
  Matrix M = Matrix::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = Ac * dt;
  M.topRightCorner(n, m) = Bc * dt;
  const Matrix E = M.exp();
  if (!E.allFinite()) {
    throw NumericalError("discretize_zoh: the matrix exponential overflowed (Ac*dt too large)");
  }
  return {E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

}  // namespace trackmpc::model
