#pragma once
// Private helpers of the primitive feasibility and collision tests: allocation-free real
// root isolation of low-degree polynomials on an interval.
//
// Method: derivative chain. Between two consecutive real roots of p' (the critical points of
// p) p is monotone, so it has at most one root there, found by a safeguarded Newton iteration
// on the bracket (bisection whenever Newton leaves it). The critical points come recursively
// from p'', ..., down to a quadratic solved in closed form. This finds every root where p
// changes sign and every root that coincides with a critical point up to rounding; it needs no
// companion matrix and no complex arithmetic, and it is exact up to the bracket tolerance.
#include <algorithm>
#include <cmath>

namespace trackmpc::multicopter::detail {

constexpr int kMaxDegree = 8;

/// Horner evaluation of c[0] + c[1] t + ... + c[deg] t^deg.
inline double poly_eval(const double* c, int deg, double t) noexcept {
  double r = c[deg];
  for (int i = deg - 1; i >= 0; --i) r = r * t + c[i];
  return r;
}

/// The unique root of a monotone polynomial on [l, r] with f(l) and f(r) of opposite signs.
inline double monotone_root(const double* c, int deg, double l, double r, double fl) noexcept {
  const double tol = 1e-13 * (1.0 + std::abs(l) + std::abs(r));
  double x = 0.5 * (l + r);
  for (int it = 0; it < 100; ++it) {
    // f and f' by Horner.
    double f = c[deg], df = 0.0;
    for (int i = deg - 1; i >= 0; --i) {
      df = df * x + f;
      f = f * x + c[i];
    }
    if (f == 0.0) return x;
    if ((f < 0.0) == (fl < 0.0)) {
      l = x;
      fl = f;
    } else {
      r = x;
    }
    double xn = (df != 0.0) ? x - f / df : 0.5 * (l + r);
    if (!(xn > l && xn < r)) xn = 0.5 * (l + r);
    if (std::abs(xn - x) <= tol || r - l <= tol) return xn;
    x = xn;
  }
  return x;
}

/// Real roots of the quadratic c0 + c1 t + c2 t² in the open interval (lo, hi), ascending.
/// Returns their number (0..2). A vanishing c2 falls back to the linear case; a double root
/// (discriminant 0) is reported once.
inline int quadratic_roots(double c0, double c1, double c2, double lo, double hi,
                           double* roots) noexcept {
  int n = 0;
  const double scale = std::abs(c0) + std::abs(c1) * std::max(1.0, std::abs(hi)) +
                       std::abs(c2) * std::max(1.0, hi * hi);
  if (std::abs(c2) * std::max(1.0, hi * hi) <= 1e-14 * scale) {
    if (c1 != 0.0) {
      const double t = -c0 / c1;
      if (t > lo && t < hi) roots[n++] = t;
    }
    return n;
  }
  const double disc = c1 * c1 - 4.0 * c2 * c0;
  if (disc < 0.0) return 0;
  // Stable form: q = −(c1 + sign(c1)√disc)/2, roots q/c2 and c0/q.
  const double sq = std::sqrt(disc);
  const double q = -0.5 * (c1 + (c1 >= 0.0 ? sq : -sq));
  double r1 = q / c2;
  double r2 = (q != 0.0) ? c0 / q : r1;
  if (r1 > r2) std::swap(r1, r2);
  if (r1 > lo && r1 < hi) roots[n++] = r1;
  if (r2 > lo && r2 < hi && (n == 0 || r2 != roots[n - 1])) roots[n++] = r2;
  return n;
}

/// Real roots of the polynomial c[0..deg] (deg <= kMaxDegree) in the open interval (lo, hi),
/// ascending, found by the derivative chain; returns their number (<= deg). Roots of even
/// multiplicity (no sign change) are found only if they coincide with a critical point
/// numerically; callers that must see touching evaluate p at the critical points themselves.
inline int roots_in_interval(const double* c, int deg, double lo, double hi,
                             double* roots) noexcept {
  if (deg <= 0) return 0;
  if (deg == 1) {
    if (c[1] == 0.0) return 0;
    const double t = -c[0] / c[1];
    if (t > lo && t < hi) {
      roots[0] = t;
      return 1;
    }
    return 0;
  }
  if (deg == 2) return quadratic_roots(c[0], c[1], c[2], lo, hi, roots);
  // d = p' ; its roots are p's critical points.
  double d[kMaxDegree];
  for (int i = 1; i <= deg; ++i) d[i - 1] = i * c[i];
  double crit[kMaxDegree];
  const int nc = roots_in_interval(d, deg - 1, lo, hi, crit);
  int n = 0;
  double xl = lo, fl = poly_eval(c, deg, lo);
  for (int i = 0; i <= nc; ++i) {
    const double xr = (i < nc) ? crit[i] : hi;
    const double fr = poly_eval(c, deg, xr);
    if (fr == 0.0) {
      if (xr < hi) roots[n++] = xr;  // exactly on a critical point (a touching root)
    } else if (fl != 0.0 && ((fl < 0.0) != (fr < 0.0))) {
      roots[n++] = monotone_root(c, deg, xl, xr, fl);
    }
    xl = xr;
    fl = fr;
  }
  return n;
}

/// Bernstein coefficients b[0..5] of the quintic c[0..5] on [0, T] (u = t/T, a_i = c_i T^i):
/// b_k = Σ_{i<=k} C(k,i)/C(5,i) a_i. b[0] = p(0) and b[5] = p(T); by the convex-hull property
/// min_k b_k <= p(t) <= max_k b_k on [0, T], a cheap and exact enclosure used to decide most
/// position tests without root finding.
inline void bernstein5(const double* c, double T, double* b) noexcept {
  double a[6];
  double Ti = 1.0;
  for (int i = 0; i < 6; ++i, Ti *= T) a[i] = c[i] * Ti;
  b[0] = a[0];
  b[1] = a[0] + 0.2 * a[1];
  b[2] = a[0] + 0.4 * a[1] + 0.1 * a[2];
  b[3] = a[0] + 0.6 * a[1] + 0.3 * a[2] + 0.1 * a[3];
  b[4] = a[0] + 0.8 * a[1] + 0.6 * a[2] + 0.4 * a[3] + 0.2 * a[4];
  b[5] = a[0] + a[1] + a[2] + a[3] + a[4] + a[5];
}

/// The critical points of p (roots of p') in (lo, hi), ascending: the candidates, with lo and
/// hi, for p's extrema on [lo, hi].
inline int critical_points(const double* c, int deg, double lo, double hi, double* out) noexcept {
  if (deg <= 1) return 0;
  double d[kMaxDegree];
  for (int i = 1; i <= deg; ++i) d[i - 1] = i * c[i];
  return roots_in_interval(d, deg - 1, lo, hi, out);
}

/// min of p on [lo, hi] (exact up to the root tolerance, which is second order in p here).
inline double min_on_interval(const double* c, int deg, double lo, double hi) noexcept {
  double crit[kMaxDegree];
  const int nc = critical_points(c, deg, lo, hi, crit);
  double m = std::min(poly_eval(c, deg, lo), poly_eval(c, deg, hi));
  for (int i = 0; i < nc; ++i) m = std::min(m, poly_eval(c, deg, crit[i]));
  return m;
}

/// max of p on [lo, hi].
inline double max_on_interval(const double* c, int deg, double lo, double hi) noexcept {
  double crit[kMaxDegree];
  const int nc = critical_points(c, deg, lo, hi, crit);
  double m = std::max(poly_eval(c, deg, lo), poly_eval(c, deg, hi));
  for (int i = 0; i < nc; ++i) m = std::max(m, poly_eval(c, deg, crit[i]));
  return m;
}

}  // namespace trackmpc::multicopter::detail
