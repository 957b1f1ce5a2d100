// Step 1 of the time-optimal jerk-limited motion between arbitrary states (see
// include/trackmpc/multicopter/jerk_limited_state.hpp and docs/multicopter_trajectories.md):
// every extremal candidate, its check, the minimum and the blocked intervals.
#include "trackmpc/multicopter/jerk_limited_state.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>

#include "multicopter/bernstein_roots.hpp"
#include "multicopter/jerk_limited_detail.hpp"

namespace trackmpc::multicopter {

using detail::end_state;
using detail::Frame;
using detail::hold;
using detail::ramp;
using detail::Shape;
using detail::up_down_up;

const char* to_string(JerkVerdict verdict) noexcept {
  switch (verdict) {
    case JerkVerdict::Ok: return "ok";
    case JerkVerdict::InvalidInput: return "invalid input (NaN/Inf state or duration)";
    case JerkVerdict::InvalidLimits: return "invalid limits";
    case JerkVerdict::StartOutsideLimits: return "start state outside the limits";
    case JerkVerdict::TargetOutsideLimits: return "target state outside the limits";
    case JerkVerdict::Unreachable: return "target unreachable within the limits";
    case JerkVerdict::DurationBlocked: return "duration infeasible (too short or blocked)";
    case JerkVerdict::NoProfileFound: return "no profile of the duration found";
  }
  return "unknown";
}

void JerkProfile::integrate(const KinematicState& start) noexcept {
  t0[0] = 0.0;
  p[0] = start.p;
  v[0] = start.v;
  a[0] = start.a;
  double a_scale = 1.0 + std::abs(start.a);
  for (std::size_t k = 0; k < 7; ++k) {
    const double h = t[k], jk = j[k];
    a_scale = std::max(a_scale, std::abs(a[k]));
    a[k] = detail::snap_hold(a[k], jk, h, a_scale);
    t0[k + 1] = t0[k] + h;
    p[k + 1] = p[k] + h * (v[k] + h * (a[k] / 2.0 + h * jk * detail::kSixth));
    v[k + 1] = v[k] + h * (a[k] + h * jk / 2.0);
    a[k + 1] = a[k] + h * jk;
  }
}

void JerkProfile::evaluate(double time, AxisState& out) const noexcept {
  if (!(time > 0.0)) {
    out = {p[0], v[0], a[0], 0.0};
    return;
  }
  if (time >= t0[7]) {
    out = {p[7], v[7], a[7], 0.0};
    return;
  }
  std::size_t k = 0;
  while (k < 6 && time >= t0[k + 1]) ++k;
  const double h = time - t0[k], jk = j[k];
  out = {p[k] + h * (v[k] + h * (a[k] / 2.0 + h * jk / 6.0)), v[k] + h * (a[k] + h * jk / 2.0),
         a[k] + h * jk, jk};
}

namespace detail {

// One direction of the change: sgn = +1 peak a_p ≥ max(aa, ab), −1 a_p ≤ min(aa, ab). NaN if it
// does not exist. inv_J = 1/J (one division per change, not eight).
static double velocity_change_dir(double sgn, double va, double aa, double vb, double ab, double A,
                                  double J, double inv_J, Shape& s, int k) noexcept {
  const double dv = vb - va, tol = 1e-12 * (1.0 + A * inv_J), aa2 = aa * aa, ab2 = ab * ab;
  // Without a plateau dv = sgn (2 a_p² − aa² − ab²) / (2J).
  const double q = sgn * J * dv + (aa2 + ab2) / 2.0;
  if (q < 0.0) return std::numeric_limits<double>::quiet_NaN();
  double ap = sgn * std::sqrt(q), tp = 0.0;
  if (std::abs(ap) > A) {
    ap = sgn * A;
    tp = (sgn * dv - (2.0 * A * A - aa2 - ab2) * (0.5 * inv_J)) / A;
  }
  const double t1 = sgn * (ap - aa) * inv_J, t3 = sgn * (ap - ab) * inv_J;
  if (t1 < -tol || t3 < -tol || tp < -tol) return std::numeric_limits<double>::quiet_NaN();
  const auto i = static_cast<std::size_t>(k);
  s.t[i] = t1;
  s.j[i] = sgn * J;
  s.t[i + 1] = tp;
  s.j[i + 1] = 0.0;
  s.t[i + 2] = t3;
  s.j[i + 2] = -sgn * J;
  return t1 + tp + t3;
}

double velocity_change(double va, double aa, double vb, double ab, double A, double J, Shape& s,
                       int k) noexcept {
  return velocity_change(va, aa, vb, ab, A, J, 1.0 / J, s, k);
}

double velocity_change(double va, double aa, double vb, double ab, double A, double J, double inv_J,
                       Shape& s, int k) noexcept {
  // The single ramp aa → ab changes the velocity by (aa + ab) |ab − aa| / (2J); a larger change
  // needs the peak above both (up), a smaller one below both (down). Near the border both
  // exist and are the same ramp: the other direction only if rounding rejected the first.
  const double direct = (aa + ab) * std::abs(ab - aa) * (0.5 * inv_J);
  const double sgn = vb - va >= direct ? 1.0 : -1.0;
  const double t = velocity_change_dir(sgn, va, aa, vb, ab, A, J, inv_J, s, k);
  return std::isnan(t) ? velocity_change_dir(-sgn, va, aa, vb, ab, A, J, inv_J, s, k) : t;
}

bool to_profile(const Frame& f, const Shape& s, const KinematicState& s0, JerkProfile& out,
                double tol_rel) noexcept {
  double total = 0.0;
  for (std::size_t k = 0; k < 7; ++k) total += std::abs(s.t[k]);
  const double tol = tol_rel * (1.0 + total);
  for (std::size_t k = 0; k < 7; ++k) {
    const double h = s.t[k];
    if (!std::isfinite(h) || h < -tol) return false;
    out.t[k] = std::max(h, 0.0);
    out.j[k] = f.d * s.j[k];
  }
  out.integrate(s0);
  return true;
}

bool check_profile(const JerkProfile& pr, const KinematicState& target, const StateLimits& l,
                   double tol, bool check_end) noexcept {
  const double v_tol = tol * std::max({1.0, l.v_max, -l.v_min});
  const double a_tol = tol * std::max(1.0, l.a_max);
  for (std::size_t k = 0; k < 8; ++k) {
    if (std::abs(pr.a[k]) > l.a_max + a_tol) return false;
    if (pr.v[k] > l.v_max + v_tol || pr.v[k] < l.v_min - v_tol) return false;
  }
  for (std::size_t k = 0; k < 7; ++k) {  // the velocity extremum inside a ramp (a = 0)
    if (pr.j[k] == 0.0) continue;
    const double ts = -pr.a[k] / pr.j[k];
    if (ts <= 0.0 || ts >= pr.t[k]) continue;
    const double vs = pr.v[k] + ts * pr.a[k] / 2.0;
    if (vs > l.v_max + v_tol || vs < l.v_min - v_tol) return false;
  }
  if (!check_end) return true;
  double p_scale = std::max(1.0, std::abs(target.p));  // rounding grows with the path's extent
  for (double pk : pr.p) p_scale = std::max(p_scale, std::abs(pk));
  const double p_tol = tol * p_scale;
  return std::abs(pr.p[7] - target.p) <= p_tol && std::abs(pr.v[7] - target.v) <= v_tol &&
         std::abs(pr.a[7] - target.a) <= a_tol;
}

}  // namespace detail

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Collects the checked candidates of step 1.
struct Collector {
  const KinematicState& s0;
  const KinematicState& sf;
  const StateLimits& l;
  std::array<JerkProfile, StateAxis::kMaxCandidates>& cand;
  int& n;
  void add(const Frame& f, const Shape& s) noexcept {
    if (n >= StateAxis::kMaxCandidates) return;
    JerkProfile& pr = cand[static_cast<std::size_t>(n)];
    if (detail::to_profile(f, s, s0, pr) && detail::check_profile(pr, sf, l)) ++n;
  }
  // Durations and limits within 1e-6: worth polishing (the slot is scratch space).
  bool plausible(const Frame& f, const Shape& s) noexcept {
    if (n >= StateAxis::kMaxCandidates) return false;
    JerkProfile& pr = cand[static_cast<std::size_t>(n)];
    return detail::to_profile(f, s, s0, pr, 1e-6) && detail::check_profile(pr, sf, l, 1e-6, false);
  }
};

// VEL: time-optimal change to (v_max, 0), cruise, time-optimal change to the target (v, a).
void add_cruise(const Frame& f, Collector& c) noexcept {
  if (!(f.v_max > 0.0)) return;
  Shape s;
  if (std::isnan(detail::velocity_change(f.s0.v, f.s0.a, f.v_max, 0.0, f.A, f.J, f.inv_J, s, 0)))
    return;
  if (std::isnan(detail::velocity_change(f.v_max, 0.0, f.sf.v, f.sf.a, f.A, f.J, f.inv_J, s, 4)))
    return;
  hold(s, 3, 0.0);
  hold(s, 3, (f.sf.p - end_state(f.s0, s).p) / f.v_max);
  c.add(f, s);
}

// NONE, ACC0, ACC1: one unknown x after the velocity equation; the position residual is
// bracketed on the admissible range of x and refined.
struct Range {
  double lo, hi;
};

// Splits [r.lo, r.hi] into the pieces outside the open intervals `ex`, where a phase duration
// would be negative (each shrunk by a relative 1e-9 so that a root at its border, a zero phase,
// stays inside a piece). Returns the number of pieces (≤ 1 + ex.size()).
int split(Range r, std::initializer_list<Range> ex, std::array<Range, 4>& piece) noexcept {
  piece[0] = r;
  int count = r.lo <= r.hi ? 1 : 0;
  for (Range e : ex) {
    const double m = 1e-9 * (1.0 + std::abs(e.lo) + std::abs(e.hi));
    e = {e.lo + m, e.hi - m};
    if (!(e.lo < e.hi)) continue;
    std::array<Range, 4> next{};
    int k = 0;
    for (int i = 0; i < count; ++i) {
      const Range p = piece[static_cast<std::size_t>(i)];
      if (e.hi <= p.lo || e.lo >= p.hi) {
        next[static_cast<std::size_t>(k++)] = p;
        continue;
      }
      if (e.lo > p.lo) next[static_cast<std::size_t>(k++)] = {p.lo, e.lo};
      if (e.hi < p.hi) next[static_cast<std::size_t>(k++)] = {e.hi, p.hi};
    }
    piece = next;
    count = k;
  }
  return count;
}

// Polishes a root y0 of the position residual r on the exact residual: Newton with the
// closed-form derivative of q = w r (w = y if weighted, else 1), while |r| decreases; if that
// leaves more than rounding (a double root, where r' vanishes), a search for a sign change in
// windows of growing width h around the point, refined by the Illinois method, or the smallest
// |r| seen.
template <class Exact>
double polish_root(Exact& exact, const std::array<double, 5>& q, bool weighted, double y0,
                   double width, double r_small) noexcept {
  double y = y0, ry = exact(y0);
  for (int it = 0; it < 4 && ry != 0.0; ++it) {
    const double dq = q[1] + y * (2.0 * q[2] + y * (3.0 * q[3] + y * 4.0 * q[4]));
    const double dr = weighted ? (dq - ry) / y : dq;  // (w r)' = w' r + w r'
    const double yn = y - ry / dr;
    const double rn = exact(yn);
    if (!(std::abs(rn) < std::abs(ry))) break;
    y = yn;
    ry = rn;
  }
  if (std::abs(ry) <= r_small) return y;
  double best = y, fbest = ry;
  for (double h = 1e-9 * width + 1e-300; h < 1e-3 * width + 1e-290; h *= 100.0) {
    const double fl = exact(y - h), fr = exact(y + h);
    if ((fl < 0.0) != (fr < 0.0)) return detail::refine_root(exact, y - h, y + h, fl, fr);
    if (std::abs(fl) < std::abs(fbest)) best = y - h, fbest = fl;
    if (std::abs(fr) < std::abs(fbest)) best = y + h, fbest = fr;
  }
  return best;
}

// The roots of the position residual r of a family in which w(y) r(y) = q(y), a quartic with
// the power coefficients q (from the family's closed form; w = y > 0 on the range if weighted,
// else 1): on each piece (the range without the intervals `ex`) q is converted to the Bernstein
// basis, its roots are isolated there (bernstein_roots.hpp) and each is polished on the exact
// residual.
template <class MakeShape>
void add_quartic_roots(const Frame& f, Collector& c, MakeShape make, const std::array<double, 5>& q,
                       bool weighted, Range r, std::initializer_list<Range> ex) noexcept {
  auto exact = [&](double y) { return end_state(f.s0, make(y)).p - f.sf.p; };
  const double r_small = 1e-13 * (1.0 + std::abs(f.s0.p) + std::abs(f.sf.p));
  std::array<Range, 4> piece{};
  const int count = split(r, ex, piece);
  for (int i = 0; i < count; ++i) {
    const double a = piece[static_cast<std::size_t>(i)].lo,
                 b = piece[static_cast<std::size_t>(i)].hi;
    double roots[8];
    const int m = detail::bernstein_roots<5>(detail::bernstein_on<5>(q, a, b - a), roots, 8);
    for (int k = 0; k < m; ++k) {
      const double y0 = a + (b - a) * roots[k];
      if (!c.plausible(f, make(y0))) continue;
      c.add(f, make(polish_root(exact, q, weighted, y0, b - a, r_small)));
    }
  }
}

// The one coefficient of a family's polynomial that carries the positions (a sum of many terms,
// see docs/multicopter_trajectories.md) from one exact residual q(y) at y instead of its long
// closed form: coef[k] = (q(y) − Σ_{i≠k} coef[i] yⁱ) / yᵏ.
void complete_coefficient(std::array<double, 5>& coef, std::size_t k, double y, double q) noexcept {
  double rest = 0.0, yk = 1.0, yi = 1.0;
  for (std::size_t i = 0; i < 5; ++i, yi *= y) {
    if (i == k) {
      yk = yi;
      continue;
    }
    rest += coef[i] * yi;
  }
  coef[k] = (q - rest) / yk;
}

// The velocity changes by (b² − a²)/(±2J) on a ramp from a to b and stays within a range of
// width W = v_max − v_min, so the first peak a1 ≤ √(a0² + 2JW) and the last a3 ≥ −√(af² + 2JW):
// with a large a_max and a small j_max the admissible ranges shrink by orders of magnitude.
double peak_bound(double a, const Frame& f) noexcept {
  return std::min(f.A, std::sqrt(a * a + 2.0 * f.J * (f.v_max - f.v_min)));
}

void add_none(const Frame& f, Collector& c) noexcept {
  const double J = f.J, A = f.A, a0 = f.s0.a, af = f.sf.a, dv = f.sf.v - f.s0.v;
  // NONE (t2 = t6 = 0): a1² − a3² = K; with u = a1 − a3 (the middle ramp is u / J long),
  // a1 = (u + K/u) / 2, a3 = (K/u − u) / 2 and |a1 + a3| ≤ 2A bounds u from below. The
  // position is a polynomial in u and 1/u.
  // |a1| ≤ A and |a3| ≤ A confine u to [A − √(A² − K), min(A + √(A² − K), A + √(A² + K))].
  const double K = J * dv + (a0 * a0 - af * af) / 2.0;
  const double lo2 = A * A - K, hi2 = A * A + K;
  if (lo2 < 0.0 || hi2 < 0.0) return;
  const double u_lo = std::max({A - std::sqrt(lo2), std::abs(K) / (2.0 * A), 1e-12 * A});
  const double u_hi =
      std::min(A + std::sqrt(std::min(lo2, hi2)), peak_bound(a0, f) + peak_bound(af, f));
  auto none = [&](double u) {
    return up_down_up(f, (u + K / u) / 2.0, 0.0, (K / u - u) / 2.0, 0.0);
  };
  // t1 ≥ 0 ⟺ u² − 2 a0 u + K ≥ 0 and t7 ≥ 0 ⟺ u² + 2 af u − K ≥ 0: their negative intervals
  // are skipped. u r(u) = c0 + c1 u + c2 u² + c4 u⁴ (no cubic term; derived symbolically, see
  // docs/multicopter_trajectories.md) with c0 = −K²/(4J²), c2 = (2J(v0 + vf) − a0² − af²)/(2J²),
  // c4 = 1/(4J²); c1 (it holds p0 − pf) from one exact residual.
  const double d1 = a0 * a0 - K, d2 = af * af + K;
  const Range e1 = d1 > 0.0 ? Range{a0 - std::sqrt(d1), a0 + std::sqrt(d1)} : Range{1, 0};
  const Range e2 = d2 > 0.0 ? Range{-af - std::sqrt(d2), -af + std::sqrt(d2)} : Range{1, 0};
  if (!(u_hi >= u_lo)) return;
  const double J2 = J * J, v_sum = f.s0.v + f.sf.v;
  std::array<double, 5> coef{-K * K / (4.0 * J2), 0.0,
                             (2.0 * J * v_sum - a0 * a0 - af * af) / (2.0 * J2), 0.0,
                             1.0 / (4.0 * J2)};
  const double u_mid = (u_lo + u_hi) / 2.0;
  complete_coefficient(coef, 1, u_mid, u_mid * (end_state(f.s0, none(u_mid)).p - f.sf.p));
  add_quartic_roots(f, c, none, coef, true, {u_lo, u_hi}, {e1, e2});
}

void add_plateaus(const Frame& f, Collector& c) noexcept {
  const double J = f.J, A = f.A, a0 = f.s0.a, af = f.sf.a, dv = f.sf.v - f.s0.v;
  // ACC0 (a1 = A, t6 = 0): t2 from the velocity equation, unknown a3 ∈ [−A, min(A, af)]. The
  // residual is a quartic in a3 (derived symbolically, docs/multicopter_trajectories.md):
  // c4 = 1/(2AJ²), c3 = −1/J², c2 = (A² + 2J vf − af²)/(2AJ²), c1 = −(2J vf − af²)/J², c0 (it
  // holds p0 − pf) from one exact residual. ACC1 likewise in a1 (v0, a0 for vf, af; c3 = 1/J²).
  const double J2 = J * J, vf = f.sf.v, v0 = f.s0.v;
  auto acc0 = [&](double a3) {
    const double t2 = (dv - (2.0 * A * A - a0 * a0 - 2.0 * a3 * a3 + af * af) / (2.0 * J)) / A;
    return up_down_up(f, A, t2, a3, 0.0);
  };
  // t2 ≥ 0 ⟺ 2 a3² ≥ 2A² − a0² + af² − 2J dv.
  const double m0 = (2.0 * A * A - a0 * a0 + af * af - 2.0 * J * dv) / 2.0;
  const Range e0 = m0 > 0.0 ? Range{-std::sqrt(m0), std::sqrt(m0)} : Range{1, 0};
  const double A1 = peak_bound(a0, f), A3 = peak_bound(af, f);
  if (A1 >= A && -A3 <= std::min(A, af)) {
    std::array<double, 5> coef{0.0, -(2.0 * J * vf - af * af) / J2,
                               (A * A + 2.0 * J * vf - af * af) / (2.0 * A * J2), -1.0 / J2,
                               1.0 / (2.0 * A * J2)};
    const double y = (std::min(A, af) - A3) / 2.0;
    complete_coefficient(coef, 0, y, end_state(f.s0, acc0(y)).p - f.sf.p);
    add_quartic_roots(f, c, acc0, coef, false, {-A3, std::min(A, af)}, {e0});
  }
  // ACC1 (a3 = −A, t2 = 0): t6 from the velocity equation, unknown a1 ∈ [max(a0, −A), A].
  auto acc1 = [&](double a1) {
    const double t6 = ((2.0 * a1 * a1 - a0 * a0 - 2.0 * A * A + af * af) / (2.0 * J) - dv) / A;
    return up_down_up(f, a1, 0.0, -A, t6);
  };
  // t6 ≥ 0 ⟺ 2 a1² ≥ a0² + 2A² − af² + 2J dv.
  const double m1 = (a0 * a0 + 2.0 * A * A - af * af + 2.0 * J * dv) / 2.0;
  const Range e1 = m1 > 0.0 ? Range{-std::sqrt(m1), std::sqrt(m1)} : Range{1, 0};
  if (A3 >= A && std::max(a0, -A) <= A1) {
    std::array<double, 5> coef{0.0, (2.0 * J * v0 - a0 * a0) / J2,
                               (A * A + 2.0 * J * v0 - a0 * a0) / (2.0 * A * J2), 1.0 / J2,
                               1.0 / (2.0 * A * J2)};
    const double y = (std::max(a0, -A) + A1) / 2.0;
    complete_coefficient(coef, 0, y, end_state(f.s0, acc1(y)).p - f.sf.p);
    add_quartic_roots(f, c, acc1, coef, false, {std::max(a0, -A), A1}, {e1});
  }
  // ACC0_ACC1 (a1 = A, a3 = −A): t6 = t2 + c from the velocity equation, the position is
  // quadratic in t2; its roots refined by the secant method on the exact residual.
  if (A1 < A || A3 < A) return;
  const double cc = ((af * af - a0 * a0) / (2.0 * J) - dv) / A;
  auto both = [&](double t2) { return up_down_up(f, A, t2, -A, t2 + cc); };
  auto r = [&](double t2) { return end_state(f.s0, both(t2)).p - f.sf.p; };
  // r(x0 + y) = r(x0) + c1 y + A y² with c1 = (3A² + 2J v0 − a0²)/J + 2A x0 (symbolically).
  const double x0 = std::max(0.0, -cc), h = 1.0 + A / J;
  const double r_small = 1e-13 * (1.0 + std::abs(f.s0.p) + std::abs(f.sf.p));
  const double r0 = r(x0), c2 = A, c1 = (3.0 * A * A + 2.0 * J * v0 - a0 * a0) / J + 2.0 * A * x0;
  const double disc = c1 * c1 - 4.0 * c2 * r0;
  if (c2 == 0.0 || disc < 0.0) return;
  const double sq = std::sqrt(disc), q = -0.5 * (c1 + std::copysign(sq, c1));
  const double xs[2] = {q / c2, q != 0.0 ? r0 / q : kNaN};
  for (double y : xs) {
    if (!std::isfinite(y) || y < -1e-9 * h) continue;
    double xa = x0 + y, ya = r(xa), xb = xa * (1.0 + 1e-9) + 1e-12, yb = r(xb);
    double best = std::abs(ya) <= std::abs(yb) ? xa : xb,
           r_best = std::min(std::abs(ya), std::abs(yb));
    // Secant on the exact residual, until it is down to rounding (as polish_root's r_small).
    for (int it = 0; it < 4 && yb != ya && std::abs(yb) > r_small; ++it) {
      const double xn = xb - yb * (xb - xa) / (yb - ya);
      xa = xb;
      ya = yb;
      xb = xn;
      yb = r(xb);
      if (std::abs(yb) < r_best) best = xb, r_best = std::abs(yb);
    }
    c.add(f, both(best));  // the best point: once converged, the secant follows rounding noise
  }
}

bool finite_state(const KinematicState& s) noexcept {
  return std::isfinite(s.p) && std::isfinite(s.v) && std::isfinite(s.a);
}

// Inside the limits, and the velocity need not leave them (the start can brake its
// acceleration to zero in time; the target can be approached with its acceleration).
bool state_inside(const KinematicState& s, const StateLimits& l, double sign) noexcept {
  const double v_tol = 1e-12 * std::max({1.0, l.v_max, -l.v_min});
  if (std::abs(s.a) > l.a_max * (1.0 + 1e-12) || s.v > l.v_max + v_tol || s.v < l.v_min - v_tol)
    return false;
  if (l.j_max == 0.0) return true;
  const double dv = sign * s.a * std::abs(s.a) / (2.0 * l.j_max);  // change until a = 0
  return s.v + dv <= l.v_max + v_tol && s.v + dv >= l.v_min - v_tol;
}

bool valid_limits(const StateLimits& l) noexcept {
  return std::isfinite(l.v_max) && std::isfinite(l.v_min) && std::isfinite(l.a_max) &&
         std::isfinite(l.j_max) && l.a_max >= 0.0 && l.j_max >= 0.0 && l.v_min <= 0.0 &&
         l.v_max >= 0.0 && l.v_min < l.v_max;
}

}  // namespace

// Without jerk (or acceleration) the acceleration is frozen: the target is reachable only along
// the one constant-acceleration motion, which then is the only feasible duration.
static int frozen_candidate(const KinematicState& s0, const KinematicState& sf,
                            const StateLimits& l, JerkProfile& out) noexcept {
  if (s0.a != sf.a) return 0;
  double T = 0.0;
  if (s0.a != 0.0) {
    T = (sf.v - s0.v) / s0.a;
  } else if (s0.v == sf.v && s0.v != 0.0) {
    T = (sf.p - s0.p) / s0.v;
  } else if (s0.v != sf.v || s0.p != sf.p) {
    return 0;
  }
  if (!(T >= 0.0)) return 0;
  out = JerkProfile{};
  out.t[3] = T;
  out.integrate(s0);
  return detail::check_profile(out, sf, l) ? 1 : 0;
}

Status StateAxis::plan(const KinematicState& start, const KinematicState& target,
                       const StateLimits& limits) noexcept {
  valid_ = false;
  n_cand_ = n_blocked_ = 0;
  if (!finite_state(start) || !finite_state(target)) {
    verdict_ = JerkVerdict::InvalidInput;
    return Status::InvalidInput;
  }
  if (!valid_limits(limits)) {
    verdict_ = JerkVerdict::InvalidLimits;
    return Status::InvalidInput;
  }
  if (!state_inside(target, limits, -1.0)) {
    verdict_ = JerkVerdict::TargetOutsideLimits;
    return Status::InvalidInput;
  }
  start_ = start;
  target_ = target;
  limits_ = limits;
  main_start_ = start;
  if (detail::brake_profile(start, limits, brake_)) {
    main_start_ = {brake_.p[7], brake_.v[7], brake_.a[7]};
  }
  if (!state_inside(main_start_, limits, 1.0)) {
    verdict_ = JerkVerdict::StartOutsideLimits;
    return Status::InvalidInput;
  }
  plan_candidates();
  if (n_cand_ == 0) {
    verdict_ = JerkVerdict::Unreachable;
    return Status::PrimalInfeasible;
  }
  t_min_ = brake_.duration() + cand_[0].duration();
  profile_ = cand_[0];
  valid_ = true;
  verdict_ = JerkVerdict::Ok;
  return Status::Ok;
}

// Step 1 from main_start_: every valid extremal, sorted, and the blocked intervals.
void StateAxis::plan_candidates() noexcept {
  const KinematicState& s0 = main_start_;
  if (limits_.j_max == 0.0 || limits_.a_max == 0.0) {
    n_cand_ = frozen_candidate(s0, target_, limits_, cand_[0]);
    if (n_cand_ == 1) {  // one duration only: every longer one is blocked
      n_blocked_ = 1;
      blocked_[0] = {cand_[0].duration(), std::numeric_limits<double>::infinity()};
    }
    return;
  }
  if (s0.p == target_.p && s0.v == target_.v && s0.a == target_.a) {
    cand_[0] = JerkProfile{};
    cand_[0].integrate(s0);
    n_cand_ = 1;
  }
  Collector c{s0, target_, limits_, cand_, n_cand_};
  for (double d : {1.0, -1.0}) {
    const Frame f = detail::make_frame(d, s0, target_, limits_);
    add_cruise(f, c);
    add_none(f, c);
    add_plateaus(f, c);
  }
  sort_candidates();
}

// Sorts the candidates by duration, merges equal durations (the same extremal found by two
// families at their common boundary) and derives the blocked intervals: the feasible durations
// of one axis are [t_0, t_1] ∪ [t_2, t_3] ∪ [t_4, ∞) over the sorted distinct extremal
// durations (Berscheid & Kröger 2021, sec. on blocked intervals: at most two).
void StateAxis::sort_candidates() noexcept {
  for (int i = 1; i < n_cand_; ++i) {  // insertion sort, n ≤ kMaxCandidates
    for (int k = i; k > 0; --k) {
      auto& lo = cand_[static_cast<std::size_t>(k - 1)];
      auto& hi = cand_[static_cast<std::size_t>(k)];
      if (hi.duration() >= lo.duration()) break;
      std::swap(lo, hi);
    }
  }
  int m = 0;
  for (int i = 0; i < n_cand_; ++i) {
    const auto& c = cand_[static_cast<std::size_t>(i)];
    if (m > 0) {
      const double prev = cand_[static_cast<std::size_t>(m - 1)].duration();
      if (c.duration() - prev <= 1e-9 * (1.0 + prev)) continue;
    }
    if (m != i) cand_[static_cast<std::size_t>(m)] = c;
    ++m;
  }
  n_cand_ = m;
  n_blocked_ = 0;
  const double t_brake = brake_.duration();
  for (int i = 1; i + 1 < n_cand_ && n_blocked_ < 2; i += 2) {
    blocked_[static_cast<std::size_t>(n_blocked_++)] = {
        t_brake + cand_[static_cast<std::size_t>(i)].duration(),
        t_brake + cand_[static_cast<std::size_t>(i + 1)].duration()};
  }
}

bool StateAxis::duration_feasible(double T) const noexcept {
  if (!valid_ || !(T >= t_min_)) return false;
  for (int i = 0; i < n_blocked_; ++i) {
    const auto& b = blocked_[static_cast<std::size_t>(i)];
    if (T > b.begin && T < b.end) return false;
  }
  return true;
}

Status StateAxis::evaluate(double t, AxisState& out) const noexcept {
  if (!valid_ || std::isnan(t)) return Status::InvalidInput;
  const double t_brake = brake_.duration();
  if (t < t_brake) {
    brake_.evaluate(t, out);
  } else {
    profile_.evaluate(t - t_brake, out);
  }
  return Status::Ok;
}

}  // namespace trackmpc::multicopter
