#include "qp/spd_inverse.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace trackmpc::qp::detail {
namespace {

// Below this order the recursion stops and the unblocked column loops run: at n = 32 the
// blocks are too small for Eigen's blocked kernels to pay their packing.
constexpr Index kBaseOrder = 32;

// X <- X⁻¹ for lower-triangular X (dtrti2's column loop): column j of X⁻¹ is −X⁻¹_jj times the
// already inverted trailing block applied to X's column j below the diagonal.
void invert_lower_unblocked(Eigen::Ref<Matrix> X) {
  const Index n = X.rows();
  for (Index j = n - 1; j >= 0; --j) {
    X(j, j) = 1.0 / X(j, j);
    const double scale = -X(j, j);
    double* __restrict x = X.col(j).data();
    // x(j+1:n) <- T x(j+1:n), T = X(j+1:n, j+1:n) lower triangular, column by column from
    // the last so that each x(k) is read before it is overwritten.
    for (Index k = n - 1; k > j; --k) {
      const double xk = x[k];
      const double* __restrict t = X.col(k).data();
      for (Index i = k + 1; i < n; ++i) x[i] += xk * t[i];
      x[k] = xk * t[k];
    }
    for (Index i = j + 1; i < n; ++i) x[i] *= scale;
  }
}

// L = [L11 0; L21 L22]:  L⁻¹ = [L11⁻¹ 0; −L22⁻¹ L21 L11⁻¹  L22⁻¹].
void invert_lower(Eigen::Ref<Matrix> X) {
  const Index n = X.rows();
  if (n <= kBaseOrder) {
    invert_lower_unblocked(X);
    return;
  }
  const Index h = (n / 2 + 3) / 4 * 4;  // a multiple of the kernels' 4-column panels
  auto L11 = X.topLeftCorner(h, h);
  auto L21 = X.bottomLeftCorner(n - h, h);
  auto L22 = X.bottomRightCorner(n - h, n - h);
  L11.triangularView<Eigen::Lower>().solveInPlace<Eigen::OnTheRight>(L21);
  L22.triangularView<Eigen::Lower>().solveInPlace(L21);
  L21 = -L21;
  invert_lower(L11);
  invert_lower(L22);
}

// The lower triangle of XᵀX in place (dlauu2's row loop): row i of the result needs rows
// i..n−1 of X, which are still X's own when row i is written.
void lower_gram_unblocked(Eigen::Ref<Matrix> X) {
  const Index n = X.rows();
  for (Index i = 0; i < n; ++i) {
    const double xii = X(i, i);
    const Index below = n - 1 - i;
    X(i, i) = X.col(i).tail(below + 1).squaredNorm();
    for (Index j = 0; j < i; ++j) {
      X(i, j) = xii * X(i, j) + X.col(i).tail(below).dot(X.col(j).tail(below));
    }
  }
}

// X = [X11 0; X21 X22]:  XᵀX = [X11ᵀX11 + X21ᵀX21, ·; X22ᵀX21, X22ᵀX22] (lower triangle).
void lower_gram(Eigen::Ref<Matrix> X) {
  const Index n = X.rows();
  if (n <= kBaseOrder) {
    lower_gram_unblocked(X);
    return;
  }
  const Index h = (n / 2 + 3) / 4 * 4;
  auto X11 = X.topLeftCorner(h, h);
  auto X21 = X.bottomLeftCorner(n - h, h);
  auto X22 = X.bottomRightCorner(n - h, n - h);
  lower_gram(X11);
  X11.selfadjointView<Eigen::Lower>().rankUpdate(X21.transpose());
  X21 = X22.transpose().triangularView<Eigen::Upper>() * X21;  // through a temporary
  lower_gram(X22);
}

// Below this many multiply-adds a product runs coefficient-based (lazyProduct): Eigen's
// blocked product packs both operands first, which costs more than the product itself here.
bool small_product(Index rows, Index cols, Index depth) {
  return rows * cols * depth <= 4096;
}

// The sweep for n <= P on a copy padded to P rows per column (buf: P·n doubles, zeros below
// row n): every column update runs over all P rows, a length known at compile time, so that
// it is a few full vector operations instead of a short loop of run-time length with its
// prologue and epilogue (the lower-triangle sweep below spends most of its time there at these
// orders). The rank-1 update is X −= s sᵀ with s = (column k)·r, r = 1/√pivot, on whole
// columns, which keeps X exactly symmetric without a mirror (s_i s_j = s_j s_i bitwise; row k
// and column k are both s·r). Columns with X(j, k) = 0 are skipped (a sparse H's zeros). On
// success buf = −H⁻¹ (its padding rows ±0).
template <int P>
bool sweep_to_buffer(Eigen::Ref<const Matrix> H, double* buf, double& min_pivot) noexcept {
  const Index n = H.rows();
  alignas(64) double s[P];
  for (Index j = 0; j < n; ++j) {
    double* __restrict b = buf + j * P;
    const double* __restrict h = H.col(j).data();
    for (Index i = 0; i < n; ++i) b[i] = h[i];
    for (Index i = n; i < P; ++i) b[i] = 0.0;
  }
  min_pivot = std::numeric_limits<double>::infinity();
  for (Index k = 0; k < n; ++k) {
    double* __restrict bk = buf + k * P;
    const double d = bk[k];
    if (!(d > 0.0)) return false;  // also NaN
    min_pivot = std::min(min_pivot, d);
    const double dinv = 1.0 / d;
    const double r = std::sqrt(dinv);
    for (int i = 0; i < P; ++i) s[i] = bk[i] * r;
    s[k] = 0.0;
    for (Index j = 0; j < n; ++j) {
      // X(j, k) = 0: column j is unchanged and X(k, j) stays 0 (testing s_j, which underflows
      // for a tiny X(j, k), would leave X(k, j) ≠ s_j·r, no longer exactly symmetric).
      if (j == k || bk[j] == 0.0) continue;
      const double sj = s[j];
      double* __restrict bj = buf + j * P;
      for (int i = 0; i < P; ++i) bj[i] -= sj * s[i];
      bj[k] = sj * r;
    }
    for (int i = 0; i < P; ++i) bk[i] = s[i] * r;
    bk[k] = -dinv;
  }
  return true;
}

template <int P>
bool sweep_padded(Eigen::Ref<Matrix> X, double& min_pivot) noexcept {
  alignas(64) double buf[P * P];
  if (!sweep_to_buffer<P>(X, buf, min_pivot)) return false;
  for (Index j = 0; j < X.cols(); ++j) {
    const double* __restrict b = buf + j * P;
    double* __restrict x = X.col(j).data();
    for (Index i = 0; i < X.rows(); ++i) x[i] = -b[i];
  }
  return true;
}

// X = [H⁻¹Aᵀ H⁻¹] from the padded −H⁻¹: column j of H⁻¹Aᵀ is Σ_k a_jk H⁻¹(:, k) over the
// nonzero a_jk, summed in P accumulators (registers: no chain through memory), then stored.
template <int P>
bool inverse_times_rows_padded(Eigen::Ref<const Matrix> H, Eigen::Ref<const RowMatrix> A,
                               Eigen::Ref<Matrix> X, double& min_pivot) noexcept {
  const Index n = H.rows();
  const Index rows = A.rows();
  alignas(64) double buf[P * P];
  if (!sweep_to_buffer<P>(H, buf, min_pivot)) return false;
  for (Index j = 0; j < n; ++j) {
    const double* __restrict b = buf + j * P;
    double* __restrict x = X.col(rows + j).data();
    for (Index i = 0; i < n; ++i) x[i] = -b[i];
  }
  for (Index j = 0; j < rows; ++j) {
    alignas(64) double acc[P] = {};
    const double* __restrict a = A.row(j).data();
    for (Index k = 0; k < n; ++k) {
      const double ak = a[k];
      if (ak == 0.0) continue;
      const double* __restrict b = buf + k * P;
      for (int i = 0; i < P; ++i) acc[i] += ak * b[i];
    }
    double* __restrict x = X.col(j).data();
    for (Index i = 0; i < n; ++i) x[i] = -acc[i];
  }
  return true;
}

// The Gram block A H⁻¹Aᵀ column by column: column j is Σ_k (H⁻¹Aᵀ)_kj A(:, k), A's columns
// copied padded to Q rows, summed in Q accumulators; its lower triangle stored.
template <int Q>
void gram_block_lower_padded(Eigen::Ref<const RowMatrix> A, Eigen::Ref<const Matrix> X,
                             Eigen::Ref<Matrix> G) noexcept {
  const Index rows = A.rows();
  const Index n = A.cols();
  alignas(64) double columns[Q * kPaddedOrder];
  for (Index k = 0; k < n; ++k) {
    double* __restrict c = columns + k * Q;
    for (Index i = 0; i < rows; ++i) c[i] = A(i, k);
    for (Index i = rows; i < Q; ++i) c[i] = 0.0;
  }
  for (Index j = 0; j < rows; ++j) {
    alignas(64) double acc[Q] = {};
    const double* __restrict x = X.col(j).data();
    for (Index k = 0; k < n; ++k) {
      const double t = x[k];
      const double* __restrict c = columns + k * Q;
      for (int i = 0; i < Q; ++i) acc[i] += t * c[i];
    }
    double* __restrict g = G.col(j).data();
    for (Index i = j; i < rows; ++i) g[i] = acc[i];
  }
}

}  // namespace

void mirror_lower(Eigen::Ref<Matrix> X) {
  const Index n = X.rows();
  for (Index j = 0; j < n; ++j) {
    for (Index i = j + 1; i < n; ++i) X(j, i) = X(i, j);
  }
}

// The three dispatches below stay written out: one generic dispatcher (a lambda per width,
// all widths inlined into one function) made the set-up of di_track_N10 and quad_hover 12 %
// slower (3.7 -> 4.1 and 9.6 -> 10.6 µs).
bool inverse_times_rows(Eigen::Ref<const Matrix> H, Eigen::Ref<const RowMatrix> A,
                        Eigen::Ref<Matrix> X, double& min_pivot) noexcept {
  const Index n = H.rows();
  eigen_assert(n <= kPaddedOrder && A.cols() == n && X.rows() == n && X.cols() == A.rows() + n);
  if (n <= 8) return inverse_times_rows_padded<8>(H, A, X, min_pivot);
  if (n <= 16) return inverse_times_rows_padded<16>(H, A, X, min_pivot);
  if (n <= 24) return inverse_times_rows_padded<24>(H, A, X, min_pivot);
  if (n <= 32) return inverse_times_rows_padded<32>(H, A, X, min_pivot);
  if (n <= 40) return inverse_times_rows_padded<40>(H, A, X, min_pivot);
  return inverse_times_rows_padded<kPaddedOrder>(H, A, X, min_pivot);
}

void gram_block_lower(Eigen::Ref<const RowMatrix> A, Eigen::Ref<const Matrix> X,
                      Eigen::Ref<Matrix> G) noexcept {
  const Index rows = A.rows();
  eigen_assert(rows <= kPaddedRows && A.cols() <= kPaddedOrder && X.rows() == A.cols() &&
               X.cols() >= rows && G.rows() >= rows && G.cols() >= rows);
  if (rows <= 8) {
    gram_block_lower_padded<8>(A, X, G);
  } else if (rows <= 16) {
    gram_block_lower_padded<16>(A, X, G);
  } else if (rows <= 24) {
    gram_block_lower_padded<24>(A, X, G);
  } else if (rows <= 32) {
    gram_block_lower_padded<32>(A, X, G);
  } else if (rows <= 40) {
    gram_block_lower_padded<40>(A, X, G);
  } else if (rows <= 48) {
    gram_block_lower_padded<48>(A, X, G);
  } else if (rows <= 56) {
    gram_block_lower_padded<56>(A, X, G);
  } else {
    gram_block_lower_padded<64>(A, X, G);
  }
}

bool spd_inverse_by_sweep(Eigen::Ref<Matrix> X, double* scratch, double& min_pivot) noexcept {
  const Index n = X.rows();
  // Padded to a multiple of 8 rows (an AVX-512 register, two AVX or four SSE2 ones), up to 48
  // (18 KB of stack): measured against the lower-triangle sweep, set-up 1.45 -> 1.37 µs on
  // di_track (n = 10), 4.7 -> 3.9 on di_track_N10 (24), 12.5 -> 11.0 on quad_hover (40).
  if (n <= 8) return sweep_padded<8>(X, min_pivot);
  if (n <= 16) return sweep_padded<16>(X, min_pivot);
  if (n <= 24) return sweep_padded<24>(X, min_pivot);
  if (n <= 32) return sweep_padded<32>(X, min_pivot);
  if (n <= 40) return sweep_padded<40>(X, min_pivot);
  if (n <= kPaddedOrder) return sweep_padded<kPaddedOrder>(X, min_pivot);
  const Index ld = X.outerStride();
  double* x = X.data();
  min_pivot = std::numeric_limits<double>::infinity();
  // Sweeping pivot k maps X to X − X(:,k)X(k,:)/X(k,k) off row and column k, X(k,:)/X(k,k) and
  // X(:,k)/X(k,k) on them and −1/X(k,k) at (k,k); after all pivots X = −H⁻¹. Only the lower
  // triangle is swept (X stays symmetric, so its upper triangle is never read): column k's
  // entries above the diagonal are row k's, X(k, 0..k−1).
  for (Index k = 0; k < n; ++k) {
    double* __restrict xk = x + k * ld;
    const double d = xk[k];
    if (!(d > 0.0)) return false;  // also NaN
    min_pivot = std::min(min_pivot, d);
    const double dinv = 1.0 / d;
    const double r = std::sqrt(dinv);
    double* __restrict s = scratch;
    for (Index i = 0; i < k; ++i) s[i] = x[i * ld + k] * r;  // X(k, i)
    s[k] = 0.0;                                              // row k is written below, not updated
    for (Index i = k + 1; i < n; ++i) s[i] = xk[i] * r;
    for (Index j = 0; j < n; ++j) {
      if (j == k) continue;
      double* __restrict xj = x + j * ld;
      const double sj = s[j];
      for (Index i = j; i < n; ++i) xj[i] -= sj * s[i];
      if (j < k) xj[k] = sj * r;  // X(k, j)/X(k, k)
    }
    for (Index i = k + 1; i < n; ++i) xk[i] *= dinv;
    xk[k] = -dinv;
  }
  // X = −H⁻¹ in the lower triangle: negated, and mirrored, so that it is exactly symmetric.
  for (Index j = 0; j < n; ++j) {
    double* __restrict xj = x + j * ld;
    for (Index i = j; i < n; ++i) xj[i] = -xj[i];
  }
  mirror_lower(X);
  return true;
}

void spd_inverse_from_factor(Eigen::Ref<Matrix> X) {
  invert_lower(X);
  lower_gram(X);
  mirror_lower(X);
}

std::vector<RowGroup> band_groups(const Index* begin, const Index* end, Index m) {
  std::vector<RowGroup> groups;
  groups.reserve(static_cast<std::size_t>(m));  // one allocation (push_back took three)
  Index r = 0;
  while (r < m) {
    const auto at = [](const Index* v, Index i) { return v[i]; };
    RowGroup g{r, 1, at(begin, r), at(end, r)};
    Index own = g.end - g.begin;  // the rows' own multiply-adds per column, summed
    while (g.row + g.count < m) {
      const Index next = g.row + g.count;
      const Index b = std::min(g.begin, at(begin, next));
      const Index e = std::max(g.end, at(end, next));
      const Index with = own + at(end, next) - at(begin, next);
      if (4 * (e - b) * (g.count + 1) > 5 * with) break;
      g.begin = b;
      g.end = e;
      own = with;
      ++g.count;
    }
    groups.push_back(g);
    r += g.count;
  }
  return groups;
}

void times_banded_transpose(Eigen::Ref<const Matrix> S, Eigen::Ref<const RowMatrix> A,
                            const std::vector<RowGroup>& groups, Eigen::Ref<Matrix> out) {
  for (const RowGroup& g : groups) {
    const Index w = g.end - g.begin;
    if (w == 0) {
      out.middleCols(g.row, g.count).setZero();
      continue;
    }
    const auto a = A.block(g.row, g.begin, g.count, w).transpose();
    if (small_product(S.rows(), g.count, w)) {
      out.middleCols(g.row, g.count).noalias() = S.middleCols(g.begin, w).lazyProduct(a);
    } else {
      out.middleCols(g.row, g.count).noalias() = S.middleCols(g.begin, w) * a;
    }
  }
}

}  // namespace trackmpc::qp::detail
