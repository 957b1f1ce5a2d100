#pragma once
// Set-up kernels of the dense active-set solver (internal): the inverse of a symmetric positive
// definite H by the symmetric sweep (no factor) or from its Cholesky factor, the product with a
// row-banded matrix, and the lower-to-upper mirror that the solver and the Condenser use to make
// their matrices exactly symmetric.
//
// H⁻¹ = L⁻ᵀL⁻¹ is formed as LAPACK's dpotri does it: the triangular inverse X = L⁻¹ in place
// (dtrtri), then the lower triangle of XᵀX in place (dlauum), each blocked recursively on
// Eigen's triangular solve, triangular product and rank-k update (Elmroth, Gustavson, Jonsson,
// Kågström, "Recursive blocked algorithms and hybrid data structures for dense matrix library
// software", SIAM Review 46 (2004) 3–45). Each costs n³/6 multiply-adds, against the n³ of n
// substitution pairs on the columns of the identity; the result is exactly symmetric.
#include <vector>

#include "trackmpc/core/types.hpp"

namespace trackmpc::qp::detail {

/// X holds a symmetric positive definite H (both triangles, equal: up to order 48 whole
/// columns are read, above only the lower triangle). On success X = H⁻¹,
/// exactly symmetric, `min_pivot` the smallest pivot (the smallest D_kk of H = L D Lᵀ, as L_kk²
/// of a Cholesky factor) and the result true; false at the first pivot that is not positive (X
/// is then partly overwritten). `scratch` holds n doubles. The symmetric sweep (Goodnight, "A
/// tutorial on the SWEEP operator", The American Statistician 33 (1979) 149–158: Gauss–Jordan
/// elimination in pivot order, no pivoting, which a positive definite H needs none of), with
/// each rank-1 update written as X −= s sᵀ, s = (column k)/√pivot, above order 48 on the lower
/// triangle only: n³/2 multiply-adds in n column sweeps, as many as a Cholesky factorisation and
/// the inverse from it (spd_inverse_from_factor()) in ~n²/2 short dot products and substitutions;
/// below n = 64 the sweep is the faster one (measured, issue 17). Above order 48 the result is
/// the lower triangle negated and mirrored. Up to order 48 the sweep runs on whole columns of a
/// copy padded to a multiple of 8 rows, whose updates are full vector operations of a length known
/// at compile time (set-up 12.5 -> 11.0 µs on quad_hover, n = 40, 1.45 -> 1.37 on di_track);
/// above, on the lower triangle in place (against whole columns in place, 14.3 -> 12.6 µs on
/// quad_hover in session 13).
bool spd_inverse_by_sweep(Eigen::Ref<Matrix> X, double* scratch, double& min_pivot) noexcept;

/// The dense solver's set-up for small problems, on the padded sweep (spd_inverse_by_sweep()):
/// for a symmetric positive definite H (n x n, both triangles, n <= kPaddedOrder) and general
/// rows A (m_gen x n, row-major), X (n x (m_gen + n)) = [H⁻¹Aᵀ  H⁻¹], H⁻¹ exactly symmetric,
/// and `min_pivot` as spd_inverse_by_sweep() gives it; false at a pivot that is not positive.
/// Each column of H⁻¹Aᵀ is summed in accumulators of a length known at compile time (the
/// padded order) over the row's nonzeros, no partial sums through memory. Needs n <=
/// kPaddedOrder (the padded H⁻¹ is on the stack: at most 18 KB).
constexpr Index kPaddedOrder = 48;
bool inverse_times_rows(Eigen::Ref<const Matrix> H, Eigen::Ref<const RowMatrix> A,
                        Eigen::Ref<Matrix> X, double& min_pivot) noexcept;
/// With X = [H⁻¹Aᵀ ...] (n x m_gen or wider, from inverse_times_rows()), n <= kPaddedOrder
/// and m_gen <= kPaddedRows: the lower triangle of G's leading m_gen x m_gen block = A H⁻¹Aᵀ (G at
/// least m_gen x m_gen; nothing else written), summed as columns Σ_k (H⁻¹Aᵀ)_kj A(:, k) in
/// accumulators of A's row count padded to a multiple of 8, with a padded copy of A's columns on
/// the stack (at most kPaddedRows · kPaddedOrder doubles, 24 KB).
constexpr Index kPaddedRows = 64;
void gram_block_lower(Eigen::Ref<const RowMatrix> A, Eigen::Ref<const Matrix> X,
                      Eigen::Ref<Matrix> G) noexcept;

/// X holds a lower-triangular Cholesky factor L of H = L Lᵀ in its lower triangle (its strict
/// upper triangle is ignored). On return X = H⁻¹, full and exactly symmetric.
void spd_inverse_from_factor(Eigen::Ref<Matrix> X);

/// Copies the strict lower triangle of the square X onto its strict upper one (X symmetric).
void mirror_lower(Eigen::Ref<Matrix> X);

/// Consecutive rows of a row-banded matrix A (row i nonzero in columns [begin[i], end[i]) only)
/// grouped so that a product over each group's common column range [begin, end) does at most
/// a quarter more multiply-adds than the rows' own bands.
struct RowGroup {
  Index row = 0, count = 0;  // rows [row, row + count)
  Index begin = 0, end = 0;  // their common column range
};
/// begin[i], end[i] for the m rows.
std::vector<RowGroup> band_groups(const Index* begin, const Index* end, Index m);

/// out = S Aᵀ for a symmetric n x n matrix S and the banded m x n matrix A, by groups:
/// out(:, group) = S(:, range) A(group, range)ᵀ.
void times_banded_transpose(Eigen::Ref<const Matrix> S, Eigen::Ref<const RowMatrix> A,
                            const std::vector<RowGroup>& groups, Eigen::Ref<Matrix> out);

}  // namespace trackmpc::qp::detail
