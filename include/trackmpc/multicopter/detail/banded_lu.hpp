#pragma once
// Banded LU factorisation (implementation detail of the waypoint solver, theory.md F.4).
//
// Without pivoting (the MINCO case: every end derivative fixed) the factors keep the bandwidths
// kl/ku of the matrix, so factorisation costs O(n·kl·ku) and each solve O(n·(kl+ku)).
// With partial pivoting (needed when end derivatives are free, whose natural boundary rows have
// a zero on the diagonal) U's upper bandwidth grows to kl+ku, as in LAPACK's dgbtrf; the row
// interchanges are applied to the right-hand side interleaved with L, as in dgbtrs.
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace trackmpc::multicopter::detail {

class BandedLu {
 public:
  /// Allocates storage for an n x n matrix with kl sub- and ku super-diagonals.
  void resize(int n, int kl, int ku, bool pivoting) {
    n_ = n;
    kl_ = kl;
    uoff_ = pivoting ? kl + ku : ku;
    ld_ = kl_ + uoff_ + 1;
    pivoting_ = pivoting;
    data_.assign(static_cast<std::size_t>(n) * ld_, 0.0);
    ipiv_.assign(pivoting ? static_cast<std::size_t>(n) : 0, 0);  // read only when pivoting
  }
  int size() const noexcept { return n_; }
  void set_zero() noexcept {
    for (double& v : data_) v = 0.0;
  }
  /// Entry (i, j); requires −uoff ≤ i − j ≤ kl.
  double& operator()(int i, int j) noexcept {
    return data_[static_cast<std::size_t>(i - j + uoff_) + static_cast<std::size_t>(j) * ld_];
  }
  double operator()(int i, int j) const noexcept {
    return data_[static_cast<std::size_t>(i - j + uoff_) + static_cast<std::size_t>(j) * ld_];
  }

  /// In-place factorisation. Returns false on a zero or non-finite pivot.
  bool factorize() noexcept {
    if (!pivoting_ && kl_ == uoff_) {
      // Compile-time bandwidths for the common orders (s = 2, 3, 4: bandwidth 2s).
      switch (kl_) {
        case 4: return factorize_fixed<4>();
        case 6: return factorize_fixed<6>();
        case 8: return factorize_fixed<8>();
        default: break;
      }
    }
    auto& A = *this;
    for (int k = 0; k < n_; ++k) {
      const int iend = std::min(k + kl_, n_ - 1);
      if (pivoting_) {
        int p = k;
        double best = std::abs(A(k, k));
        for (int i = k + 1; i <= iend; ++i) {
          if (std::abs(A(i, k)) > best) {
            best = std::abs(A(i, k));
            p = i;
          }
        }
        ipiv_[static_cast<std::size_t>(k)] = p;
        if (p != k) {
          const int jend = std::min(k + uoff_, n_ - 1);
          for (int j = k; j <= jend; ++j) std::swap(A(k, j), A(p, j));
        }
      }
      const double pivot = A(k, k);
      if (pivot == 0.0 || !std::isfinite(pivot)) return false;
      const double inv = 1.0 / pivot;
      for (int i = k + 1; i <= iend; ++i) A(i, k) *= inv;
      const int jend = std::min(k + uoff_, n_ - 1);
      for (int j = k + 1; j <= jend; ++j) {
        const double akj = A(k, j);
        if (akj == 0.0) continue;
        for (int i = k + 1; i <= iend; ++i) A(i, j) -= A(i, k) * akj;
      }
    }
    return true;
  }

  /// B ← A⁻¹ B for an n-row matrix B (any number of columns).
  template <class Mat>
  void solve(Mat& B) const noexcept {
    if constexpr (Mat::IsRowMajor || Mat::ColsAtCompileTime == 1) {
      if (!pivoting_ && kl_ == uoff_ && B.cols() <= 3) {
        switch (kl_) {
          case 4: return solve_fixed<4>(B.data(), static_cast<int>(B.cols()));
          case 6: return solve_fixed<6>(B.data(), static_cast<int>(B.cols()));
          case 8: return solve_fixed<8>(B.data(), static_cast<int>(B.cols()));
          default: break;
        }
      }
    }
    const auto& A = *this;
    for (int k = 0; k < n_; ++k) {
      if (pivoting_) {
        const int p = ipiv_[static_cast<std::size_t>(k)];
        if (p != k) B.row(k).swap(B.row(p));
      }
      const int iend = std::min(k + kl_, n_ - 1);
      for (int i = k + 1; i <= iend; ++i) {
        const double l = A(i, k);
        if (l != 0.0) B.row(i) -= l * B.row(k);
      }
    }
    for (int k = n_ - 1; k >= 0; --k) {
      B.row(k) /= A(k, k);
      const int ibeg = std::max(0, k - uoff_);
      for (int i = ibeg; i < k; ++i) {
        const double u = A(i, k);
        if (u != 0.0) B.row(i) -= u * B.row(k);
      }
    }
  }

  /// B ← A⁻ᵀ B (the adjoint solve of MINCO's gradients).
  template <class Mat>
  void solve_transposed(Mat& B) const noexcept {
    const auto& A = *this;
    // Uᵀ y = b (forward, column k of U is row k of Uᵀ).
    for (int k = 0; k < n_; ++k) {
      const int ibeg = std::max(0, k - uoff_);
      for (int i = ibeg; i < k; ++i) {
        const double u = A(i, k);
        if (u != 0.0) B.row(k) -= u * B.row(i);
      }
      B.row(k) /= A(k, k);
    }
    // Lᵀ x = y (backward), then undo the interchanges in reverse order.
    for (int k = n_ - 1; k >= 0; --k) {
      const int iend = std::min(k + kl_, n_ - 1);
      for (int i = k + 1; i <= iend; ++i) {
        const double l = A(i, k);
        if (l != 0.0) B.row(k) -= l * B.row(i);
      }
      if (pivoting_) {
        const int p = ipiv_[static_cast<std::size_t>(k)];
        if (p != k) B.row(k).swap(B.row(p));
      }
    }
  }

 private:
  // Pivot-free kernels with kl = ku = W known at compile time (column-major band storage:
  // column j holds rows j−W..j+W at offsets 0..2W).
  template <int W>
  bool factorize_fixed() noexcept {
    constexpr int ld = 2 * W + 1;
    double* a = data_.data();
    for (int k = 0; k < n_; ++k) {
      double* ck = a + static_cast<std::size_t>(k) * ld;  // ck[W + r] = A(k + r, k)
      const double pivot = ck[W];
      if (pivot == 0.0 || !std::isfinite(pivot)) return false;
      const double inv = 1.0 / pivot;
      const int rmax = std::min(W, n_ - 1 - k);
      if (rmax == W) {
        for (int r = 1; r <= W; ++r) ck[W + r] *= inv;
        for (int c = 1; c <= W; ++c) {
          double* cj = a + static_cast<std::size_t>(k + c) * ld + (W - c);  // cj[r] = A(k+r, k+c)
          const double akj = cj[0];
          if (akj == 0.0) continue;
          for (int r = 1; r <= W; ++r) cj[r] -= ck[W + r] * akj;
        }
      } else {
        for (int r = 1; r <= rmax; ++r) ck[W + r] *= inv;
        for (int c = 1; c <= rmax; ++c) {
          double* cj = a + static_cast<std::size_t>(k + c) * ld + (W - c);
          const double akj = cj[0];
          if (akj == 0.0) continue;
          for (int r = 1; r <= rmax; ++r) cj[r] -= ck[W + r] * akj;
        }
      }
    }
    return true;
  }

  // Row k of the right-hand side is b[k·nc .. k·nc + nc) (row-major or a single column).
  template <int W>
  void solve_fixed(double* b, int nc) const noexcept {
    constexpr int ld = 2 * W + 1;
    const double* a = data_.data();
    for (int k = 0; k < n_; ++k) {
      const double* ck = a + static_cast<std::size_t>(k) * ld;
      const double* bk = b + static_cast<std::size_t>(k) * nc;
      const int rmax = std::min(W, n_ - 1 - k);
      for (int r = 1; r <= rmax; ++r) {
        const double l = ck[W + r];
        if (l == 0.0) continue;
        double* bi = b + static_cast<std::size_t>(k + r) * nc;
        for (int c = 0; c < nc; ++c) bi[c] -= l * bk[c];
      }
    }
    for (int k = n_ - 1; k >= 0; --k) {
      const double* ck = a + static_cast<std::size_t>(k) * ld;  // ck[W − r] = A(k − r, k)
      double* bk = b + static_cast<std::size_t>(k) * nc;
      const double inv = 1.0 / ck[W];
      for (int c = 0; c < nc; ++c) bk[c] *= inv;
      const int rmax = std::min(W, k);
      for (int r = 1; r <= rmax; ++r) {
        const double u = ck[W - r];
        if (u == 0.0) continue;
        double* bi = b + static_cast<std::size_t>(k - r) * nc;
        for (int c = 0; c < nc; ++c) bi[c] -= u * bk[c];
      }
    }
  }

  int n_ = 0, kl_ = 0, uoff_ = 0, ld_ = 1;
  bool pivoting_ = false;
  std::vector<double> data_;
  std::vector<int> ipiv_;
};

}  // namespace trackmpc::multicopter::detail
