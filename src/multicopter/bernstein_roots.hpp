#pragma once
// Real roots of a polynomial on an interval, isolated in the Bernstein basis (a private helper of
// jerk_limited_state.cpp). The number of sign changes of the Bernstein coefficients on an interval
// bounds the number of roots there and has the same parity (Descartes' rule in the Bernstein form,
// the variation-diminishing property: Farouki & Rajan, "On the numerical condition of polynomials
// in Bernstein form", CAGD 4, 1987; Lane & Riesenfeld, "Bounds on a polynomial", BIT 21, 1981): no
// change, no root; one change, exactly one root, refined by the Illinois method; more, the interval
// is halved by de Casteljau's algorithm. Most families of a random instance have no root on their
// range, and that costs a change of basis and one sign count. No allocation.
#include <array>
#include <cmath>
#include <cstddef>

#include "multicopter/jerk_limited_detail.hpp"

namespace trackmpc::multicopter::detail {

/// The Bernstein coefficients on [a, a + w] (in t ∈ [0, 1], y = a + w t) of the polynomial
/// Σ_k c_k y^k of degree N − 1: the Taylor coefficients at a, scaled by w^k, then
/// b_i = Σ_{k ≤ i} C(i, k) / C(N − 1, k) g_k (the power-to-Bernstein conversion, Farouki & Rajan
/// 1987).
template <int N>
std::array<double, N> bernstein_on(const std::array<double, N>& c, double a, double w) noexcept {
  constexpr std::size_t n = N;
  std::array<double, N> g = c;
  for (std::size_t k = 0; k + 1 < n; ++k)  // Taylor shift to a (repeated synthetic division)
    for (std::size_t i = n - 1; i > k; --i) g[i - 1] += a * g[i];
  double scale = 1.0;
  for (std::size_t k = 0; k < n; ++k, scale *= w) g[k] *= scale;
  std::array<double, N> b{};
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0, binom_ik = 1.0, binom_nk = 1.0;  // C(i, k), C(n − 1, k)
    for (std::size_t k = 0; k <= i; ++k) {
      sum += binom_ik / binom_nk * g[k];
      binom_ik = binom_ik * static_cast<double>(i - k) / static_cast<double>(k + 1);
      binom_nk = binom_nk * static_cast<double>(n - 1 - k) / static_cast<double>(k + 1);
    }
    b[i] = sum;
  }
  return b;
}

template <int N>
int sign_changes(const std::array<double, N>& b) noexcept {
  int changes = 0;
  double last = 0.0;
  for (double x : b) {
    if (x == 0.0) continue;
    if (last != 0.0 && (x < 0.0) != (last < 0.0)) ++changes;
    last = x;
  }
  return changes;
}

/// Splits the Bernstein coefficients of [s0, s1] at the midpoint (de Casteljau).
template <int N>
void bernstein_halve(const std::array<double, N>& b, std::array<double, N>& left,
                     std::array<double, N>& right) noexcept {
  std::array<double, N> w = b;
  for (std::size_t r = 0; r < static_cast<std::size_t>(N); ++r) {
    left[r] = w[0];
    right[static_cast<std::size_t>(N) - 1 - r] = w[static_cast<std::size_t>(N) - 1 - r];
    for (std::size_t i = 0; i + 1 + r < static_cast<std::size_t>(N); ++i)
      w[i] = 0.5 * (w[i] + w[i + 1]);
  }
}

/// The value at s of the polynomial with Bernstein coefficients b on [0, 1] (de Casteljau: the
/// error is relative to the coefficients near s, so values near a small end stay accurate where
/// a Chebyshev or power series loses them to the polynomial's overall size).
template <int N>
double bernstein_value(const std::array<double, N>& b, double s) noexcept {
  std::array<double, N> w = b;
  const double r = 1.0 - s;
  for (std::size_t n = static_cast<std::size_t>(N) - 1; n >= 1; --n)
    for (std::size_t i = 0; i < n; ++i) w[i] = r * w[i] + s * w[i + 1];
  return w[0];
}

/// The roots of the polynomial with Bernstein coefficients b on [0, 1], ascending;
/// at most max_roots. Clusters of roots closer than 1e-9 are reported once (at their middle; a
/// double root of a time-optimal profile at the border of a family); a dip of |p| to below
/// 1e-6 of its neighbouring values (+1e-13) that does not cross zero is reported at its minimum
/// (rounding may have lifted a double root), the caller checks every root.
template <int N>
int bernstein_roots(const std::array<double, N>& b, double* roots, int max_roots) noexcept {
  auto p = [&b](double s) { return bernstein_value<N>(b, s); };
  // The roots are polished on the exact residual afterwards (Newton): 1e-9 of the piece is enough.
  constexpr double kTol = 1e-9;
  struct Node {
    double s0, s1;
    std::array<double, N> b;
  };
  std::array<Node, 64> stack;  // depth-first, right child pushed first: roots come ascending
  int top = 0, count = 0;
  stack[0] = {0.0, 1.0, b};
  ++top;
  auto add = [&](double s) {
    if (count < max_roots) roots[count++] = s;
  };
  while (top > 0 && count < max_roots) {
    const Node node = stack[static_cast<std::size_t>(--top)];
    const int changes = sign_changes<N>(node.b);
    const double f0 = node.b[0], f1 = node.b[static_cast<std::size_t>(N) - 1];
    if (changes == 0) {
      if (f0 == 0.0) add(node.s0);
      continue;
    }
    if (f0 == 0.0) add(node.s0);
    if (changes == 1 && f0 != 0.0 && f1 != 0.0) {
      add(refine_root<true>(p, node.s0, node.s1, f0, f1, kTol));
      continue;
    }
    const double mid = 0.5 * (node.s0 + node.s1);
    if (node.s1 - node.s0 <= 1e-9 || top + 2 > static_cast<int>(stack.size())) {
      add(mid);
      continue;
    }
    Node left{node.s0, mid, {}}, right{mid, node.s1, {}};
    bernstein_halve<N>(node.b, left.b, right.b);
    if (f0 != 0.0 && f1 != 0.0 && (f0 < 0.0) == (f1 < 0.0) && sign_changes<N>(left.b) == 0 &&
        sign_changes<N>(right.b) == 0) {
      // An even number of roots or none: a dip towards zero. Its minimum, found from the
      // three values at s0, mid, s1 by successive parabolic interpolation.
      const double fm = right.b[0], s = f0 > 0.0 ? 1.0 : -1.0;
      if (s * fm < s * f0 && s * fm < s * f1) {
        bool crossed = false;
        const double xm =
            parabolic_min(p, s, node.s0, s * f0, mid, s * fm, node.s1, s * f1, &crossed);
        const double pm = p(xm);
        if (crossed) {
          add(refine_root<true>(p, node.s0, xm, f0, pm, kTol));
          add(refine_root<true>(p, xm, node.s1, pm, f1, kTol));
        } else if (std::abs(pm) < 1e-6 * std::min(std::abs(f0), std::abs(f1)) + 1e-13) {
          add(xm);
        }
        continue;
      }
    }
    stack[static_cast<std::size_t>(top++)] = right;
    stack[static_cast<std::size_t>(top++)] = left;
  }
  return count;
}

}  // namespace trackmpc::multicopter::detail
