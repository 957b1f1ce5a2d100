#pragma once
// Private helpers of jerk_limited_state.cpp and jerk_limited_sync.cpp: the mirrored problem
// frame, seven-phase shapes, the time-optimal acceleration change (the second-order problem in
// the velocity), the root finder and the candidate check. No allocation anywhere.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "trackmpc/multicopter/jerk_limited_state.hpp"

namespace trackmpc::multicopter::detail {

/// The problem seen in direction d = ±1: states multiplied by d, velocity limits swapped for
/// d = −1 (so that "up" families computed in the frame cover the mirrored ones).
struct Frame {
  double d = 1.0;
  KinematicState s0{}, sf{};
  double v_max = 1.0, v_min = -1.0, A = 1.0, J = 1.0;
  double inv_J = 1.0;  ///< 1.0 / J, for the ramps and velocity changes
};

inline Frame make_frame(double d, const KinematicState& s0, const KinematicState& sf,
                        const StateLimits& l) noexcept {
  Frame f;
  f.d = d;
  f.s0 = {d * s0.p, d * s0.v, d * s0.a};
  f.sf = {d * sf.p, d * sf.v, d * sf.a};
  f.v_max = d > 0 ? l.v_max : -l.v_min;
  f.v_min = d > 0 ? l.v_min : -l.v_max;
  f.A = l.a_max;
  f.J = l.j_max;
  f.inv_J = 1.0 / l.j_max;  // inf for J = 0, as the divisions it replaces
  return f;
}

/// Phase durations and jerks (durations may be negative while a root is being searched; such a
/// shape is rejected by the check).
struct Shape {
  std::array<double, 7> t{};
  std::array<double, 7> j{};
};

/// A ramp of phase k from acceleration `from` to `to` with the signed jerk `jerk`.
inline void ramp(Shape& s, int k, double from, double to, double jerk) noexcept {
  const auto i = static_cast<std::size_t>(k);
  s.t[i] = (to - from) / jerk;
  s.j[i] = jerk;
}

/// A phase of zero jerk and duration h.
inline void hold(Shape& s, int k, double h) noexcept {
  const auto i = static_cast<std::size_t>(k);
  s.t[i] = h;
  s.j[i] = 0.0;
}

/// The end state of a shape from s0 (exact integration of piecewise-constant jerk).
/// A hold (zero jerk) after a ramp meant to end at a = 0 (a cruise) starts at exactly 0: the
/// ramp's rounding (~1e-15) would otherwise grow quadratically in the position over a long
/// cruise. JerkProfile::integrate applies the same rule, so residuals and profiles agree.
inline double snap_hold(double a, double jerk, double h, double a_scale) noexcept {
  return jerk == 0.0 && h > 0.0 && std::abs(a) <= 1e-13 * a_scale ? 0.0 : a;
}

/// 1/6 as a product: a division per phase was the throughput limit of the residuals (the
/// product differs from h·j/6 by at most an ulp of that term; JerkProfile::integrate, which
/// the profiles come from, uses the same product).
constexpr double kSixth = 1.0 / 6.0;

inline KinematicState end_state(const KinematicState& s0, const Shape& s) noexcept {
  double p = s0.p, v = s0.v, a = s0.a, a_scale = 1.0 + std::abs(s0.a);
  for (std::size_t k = 0; k < 7; ++k) {
    const double h = s.t[k], j = s.j[k];
    // A phase of zero duration changes nothing (snap_hold needs h > 0, and the next phase
    // takes the same |a| into a_scale): skipped, which is exact and saves the two empty middle
    // phases of every up_down_up shape.
    if (h == 0.0) continue;
    a_scale = std::max(a_scale, std::abs(a));
    a = snap_hold(a, j, h, a_scale);
    p += h * (v + h * (a / 2.0 + h * j * kSixth));
    v += h * (a + h * j / 2.0);
    a += h * j;
  }
  return {p, v, a};
}

/// Up-down-up acceleration without cruise: a0 → a1 (+J), hold a1 for t2, a1 → a3 (−J), hold
/// a3 for t6, a3 → af (+J).
/// The ramps' durations are products with f.inv_J (this shape is built for every residual the
/// root searches evaluate; three divisions were a large part of its cost).
inline Shape up_down_up(const Frame& f, double a1, double t2, double a3, double t6) noexcept {
  Shape s;
  s.t[0] = (a1 - f.s0.a) * f.inv_J;
  s.j[0] = f.J;
  hold(s, 1, t2);
  s.t[2] = (a3 - a1) * -f.inv_J;
  s.j[2] = -f.J;
  hold(s, 3, 0.0);
  hold(s, 4, 0.0);
  hold(s, 5, t6);
  s.t[6] = (f.sf.a - a3) * f.inv_J;
  s.j[6] = f.J;
  return s;
}

inline double sum(const std::array<double, 7>& t) noexcept {
  double s = 0.0;
  for (double x : t) s += x;
  return s;
}

/// The time-optimal change of (v, a) from (va, aa) to (vb, ab) under |a| ≤ A, |j| ≤ J (the
/// second-order problem in the velocity: ramp to a peak a_p, hold a_p if |a_p| = A, ramp to
/// ab). Writes phases k, k+1, k+2 and returns their duration, or NaN if no such change exists.
double velocity_change(double va, double aa, double vb, double ab, double A, double J, Shape& s,
                       int k) noexcept;
/// The same with 1/J given (Frame::inv_J, the same number as 1.0 / J): no division per call,
/// for the residuals of the cruise families.
double velocity_change(double va, double aa, double vb, double ab, double A, double J, double inv_J,
                       Shape& s, int k) noexcept;

/// Illinois (modified regula falsi) refinement of a bracketed root of f on [x0, x1]. Safeguarded
/// (for cheap f): a bisection whenever two steps have not halved the bracket, since values that
/// differ by many orders of magnitude at the two ends stall regula falsi at the smaller one.
/// Stops when the bracket is below x_tol relative (the default: a few ulp) or |f| ≤ f_tol.
template <bool Safeguarded = false, class F>
double refine_root(F& f, double x0, double x1, double f0, double f1, double x_tol = 4e-16,
                   double f_tol = 0.0) noexcept {
  int side = 0;
  double width_1 = std::abs(x1 - x0), width_2 = std::numeric_limits<double>::infinity();
  for (int it = 0; it < 100; ++it) {
    const double width = std::abs(x1 - x0);
    const double x =
        Safeguarded && width > 0.5 * width_2 ? 0.5 * (x0 + x1) : (x0 * f1 - x1 * f0) / (f1 - f0);
    width_2 = width_1;
    width_1 = width;
    const double fx = f(x);
    if (std::abs(fx) <= f_tol || !std::isfinite(fx)) return x;
    if ((fx < 0.0) == (f1 < 0.0)) {
      x1 = x;
      f1 = fx;
      if (side == -1) f0 /= 2.0;
      side = -1;
    } else {
      x0 = x;
      f0 = fx;
      if (side == +1) f1 /= 2.0;
      side = +1;
    }
    if (std::abs(x1 - x0) <= x_tol * (std::abs(x0) + std::abs(x1)) + 1e-300) break;
  }
  return std::abs(f0) < std::abs(f1) ? x0 : x1;
}

/// Looks for the minimum of s·f > 0 inside the bracket (xa, xb, xc), fb ≤ fa, fc (values of
/// s·f), by successive parabolic interpolation (at most 16 steps). Returns the x where s·f
/// became ≤ 0 (a crossing: two roots on either side) with *crossed = true, or the last minimiser.
template <class F>
double parabolic_min(F& f, double s, double xa, double fa, double xb, double fb, double xc,
                     double fc, bool* crossed) noexcept {
  *crossed = false;
  for (int it = 0; it < 16 && xc - xa > 1e-9 * (std::abs(xa) + std::abs(xc)); ++it) {
    const double p = (xb - xa) * (fb - fc), q = (xb - xc) * (fb - fa);
    const double den = 2.0 * (p - q);
    double xv = den != 0.0 ? xb - ((xb - xa) * p - (xb - xc) * q) / den : 0.5 * (xa + xc);
    if (!(xv > xa && xv < xc) || xv == xb)
      xv = xb - xa > xc - xb ? 0.5 * (xa + xb) : 0.5 * (xb + xc);
    const double fv = s * f(xv);
    if (!std::isfinite(fv)) break;
    if (fv <= 0.0) {
      *crossed = true;
      return xv;
    }
    if (xv < xb) {
      if (fv < fb) {
        xc = xb, fc = fb, xb = xv, fb = fv;
      } else {
        xa = xv, fa = fv;
      }
    } else {
      if (fv < fb) {
        xa = xb, fa = fb, xb = xv, fb = fv;
      } else {
        xc = xv, fc = fv;
      }
    }
  }
  return xb;
}

/// The roots of f on [lo, hi]: n uniform samples, every sign change refined; where |f| has a
/// local minimum between samples of one sign, the extremum is located and, if it reaches or
/// crosses zero, its root(s) added (double roots are typical of time-optimal profiles at the
/// border of a family). At most max_roots are written to roots; returns how many. A refinement
/// stops once |f| ≤ f_tol.
template <class F>
int find_roots(F&& f, double lo, double hi, int n, double* roots, int max_roots,
               double f_tol = 0.0) noexcept {
  if (!(hi >= lo)) return 0;
  int count = 0;
  auto add = [&](double x) {
    if (count < max_roots) roots[count++] = x;
  };
  double xp = lo, fp = std::numeric_limits<double>::quiet_NaN();
  double x0 = lo, f0 = f(lo);
  for (int i = 1; i <= n; ++i) {
    const double x1 = i == n ? hi : lo + (hi - lo) * i / n;
    const double f1 = f(x1);
    const bool finite = std::isfinite(f0) && std::isfinite(f1);
    if (f0 == 0.0) {
      add(x0);
    } else if (std::isfinite(f0) != std::isfinite(f1)) {
      // The family's domain ends between the samples: find its edge by bisection and look for a
      // sign change between the finite sample and the edge.
      double xin = std::isfinite(f0) ? x0 : x1, xout = std::isfinite(f0) ? x1 : x0;
      const double fin = std::isfinite(f0) ? f0 : f1;
      double fe = fin;
      for (int it = 0; it < 48; ++it) {
        const double xm = (xin + xout) / 2.0, fm = f(xm);
        if (std::isfinite(fm)) {
          xin = xm;
          fe = fm;
        } else {
          xout = xm;
        }
      }
      if (fe != 0.0 && (fe < 0.0) != (fin < 0.0)) {
        const double xa = std::isfinite(f0) ? x0 : xin, xb = std::isfinite(f0) ? xin : x1;
        const double fa = std::isfinite(f0) ? f0 : fe, fb = std::isfinite(f0) ? fe : f1;
        add(refine_root(f, xa, xb, fa, fb, 4e-16, f_tol));
      } else if (std::abs(fe) < 1e-13) {
        add(xin);
      }
    } else if (finite && f1 != 0.0 && (f0 < 0.0) != (f1 < 0.0)) {
      add(refine_root(f, x0, x1, f0, f1, 4e-16, f_tol));
    } else if (finite && std::isfinite(fp) && (fp < 0.0) == (f0 < 0.0) &&
               std::abs(f0) <= std::abs(fp) && std::abs(f0) <= std::abs(f1)) {
      const double s = f0 > 0.0 ? 1.0 : -1.0;
      bool crossed = false;
      const double xm = parabolic_min(f, s, xp, s * fp, x0, s * f0, x1, s * f1, &crossed);
      const double fm = f(xm);
      if (crossed) {
        add(refine_root(f, xp, xm, fp, fm, 4e-16, f_tol));
        add(refine_root(f, xm, x1, fm, f1, 4e-16, f_tol));
      } else if (std::isfinite(fm) && std::abs(fm) < 1e-6 * std::abs(f0) + 1e-13) {
        add(xm);  // a double root (the check decides whether it is close enough)
      }
    }
    xp = x0;
    fp = f0;
    x0 = x1;
    f0 = f1;
  }
  if (f0 == 0.0) add(x0);
  return count;
}

/// Converts a frame shape to a profile in the original coordinates: negative durations down to
/// −tol (relative; rounding) become 0, the jerks are multiplied by d, the profile is integrated
/// from s0. Returns false if a duration is NaN or negative beyond rounding.
bool to_profile(const Frame& f, const Shape& s, const KinematicState& s0, JerkProfile& out,
                double tol = 1e-12) noexcept;

/// True iff the integrated profile respects every limit (at phase boundaries and at the
/// velocity extremum inside each ramp) and ends at the target (position to 1e-9, relative to
/// max(1, |p| at the target and at every phase boundary), velocity and acceleration likewise).
/// With tol ≠ 1e-9 every tolerance is that (relative); with check_end = false the end state is
/// not compared (a plausibility test of a root before it is polished).
bool check_profile(const JerkProfile& pr, const KinematicState& target, const StateLimits& l,
                   double tol = 1e-9, bool check_end = true) noexcept;

/// The brake pre-trajectory from s0 (jerk_limited_brake.cpp): false (and a zero-duration out)
/// if s0 needs none or none is possible; otherwise out holds at most two phases whose end state
/// is inside the limits.
bool brake_profile(const KinematicState& s0, const StateLimits& l, JerkProfile& out) noexcept;

/// Step 2 for one axis in one frame: a profile of exactly T, or false.
bool profile_of_duration(const Frame& f, double T, const KinematicState& s0,
                         const KinematicState& sf, const StateLimits& l, JerkProfile& out) noexcept;

}  // namespace trackmpc::multicopter::detail
