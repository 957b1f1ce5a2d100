#pragma once
// Argument checks for set-up code. Each throws a trackmpc::InvalidArgument (or
// DimensionError) whose message names the argument and states expected vs. actual.
#include <string>

#include "trackmpc/core/types.hpp"

namespace trackmpc {

/// "3x2" (rows x cols).
std::string shape_string(Index rows, Index cols);

/// Throws DimensionError unless M is rows x cols.
void check_shape(MatrixCRef M, Index rows, Index cols, const std::string& name);
/// Throws DimensionError unless v has `size` entries.
void check_size(VectorCRef v, Index size, const std::string& name);
/// Throws DimensionError unless M is square.
void check_square(MatrixCRef M, const std::string& name);
/// Throws InvalidArgument if any entry is NaN or infinite.
void check_finite(MatrixCRef M, const std::string& name);
/// The default relative tolerance of check_symmetric(): |M_ij − M_ji| <= tol·max(1, max |M_ij|).
/// Every symmetry test of a set-up uses it (the dense solver's fused symmetrisation too), so
/// all of them reject the same matrices.
inline constexpr double kSymmetryTolerance = 1e-9;

/// Throws InvalidArgument unless M is symmetric to a relative tolerance.
void check_symmetric(MatrixCRef M, const std::string& name, double tol = kSymmetryTolerance);
/// Throws InvalidArgument unless M is symmetric positive definite (Cholesky succeeds).
void check_positive_definite(MatrixCRef M, const std::string& name);
/// Throws InvalidArgument unless M is symmetric positive semidefinite (eigenvalues >= -tol*|M|).
void check_positive_semidefinite(MatrixCRef M, const std::string& name, double tol = 1e-10);
/// Throws InvalidArgument unless value > 0 (and finite).
void check_positive(double value, const std::string& name);
/// Throws InvalidArgument unless lower <= upper elementwise (NaN rejected, +-inf allowed).
void check_bounds(VectorCRef lower, VectorCRef upper, const std::string& name);

/// True if every entry is finite (real-time safe, no allocation).
inline bool all_finite(MatrixCRef M) noexcept {
  return M.allFinite();
}

}  // namespace trackmpc
