// Step 2 of the jerk-limited motion between arbitrary states (a profile of a given duration)
// and the synchronisation of three axes (include/trackmpc/multicopter/jerk_limited_state.hpp).
#include <algorithm>
#include <cmath>
#include <limits>

#include "multicopter/jerk_limited_detail.hpp"
#include "trackmpc/multicopter/jerk_limited_state.hpp"

namespace trackmpc::multicopter {

using detail::end_state;
using detail::Frame;
using detail::hold;
using detail::ramp;
using detail::Shape;
using detail::up_down_up;

namespace detail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Target {
  const KinematicState& s0;
  const KinematicState& sf;
  const StateLimits& l;
  double T;
  JerkProfile& out;
  bool accept(const Frame& f, const Shape& s) const noexcept {
    return to_profile(f, s, s0, out) && check_profile(out, sf, l) &&
           std::abs(out.duration() - T) <= 1e-9 * (1.0 + T);
  }
};

// Brackets the roots of the position residual of a one-parameter family and accepts the first
// root whose profile passes the check.
template <class MakeShape>
bool first_root(const Frame& f, const Target& g, MakeShape make, double lo, double hi,
                int n) noexcept {
  auto r = [&](double x) { return end_state(f.s0, make(x)).p - f.sf.p; };
  // The residual's own rounding: a few ulp of the largest position the path can reach.
  const double v_abs = std::max(f.v_max, -f.v_min);
  const double f_tol = 2e-16 * (1.0 + std::abs(f.s0.p) + std::abs(f.sf.p) + v_abs * g.T);
  double roots[8];
  const int m = find_roots(r, lo, hi, n, roots, 8, f_tol);
  for (int i = 0; i < m; ++i) {
    if (g.accept(f, make(roots[i]))) return true;
  }
  return false;
}

// Free cruise level vc: time-optimal change to (vc, 0), cruise for what remains of T,
// time-optimal change to the target (v, a). The position residual is continuous in vc.
bool cruise_family(const Frame& f, const Target& g, bool fine) noexcept {
  auto make = [&](double vc) {
    Shape s;
    const double t1 = velocity_change(f.s0.v, f.s0.a, vc, 0.0, f.A, f.J, f.inv_J, s, 0);
    const double t2 = velocity_change(vc, 0.0, f.sf.v, f.sf.a, f.A, f.J, f.inv_J, s, 4);
    hold(s, 3, g.T - t1 - t2);  // NaN if a change does not exist: the residual is NaN too
    return s;
  };
  // The whole range first (the residual is nearly linear in vc for long durations, so one sign
  // change between the velocity limits is the common case), then a coarse pass, or a fine one.
  if (fine) return first_root(f, g, make, f.v_min, f.v_max, 48);
  return first_root(f, g, make, f.v_min, f.v_max, 1) || first_root(f, g, make, f.v_min, f.v_max, 8);
}

// A ramp from x to y at full jerk in whichever direction: duration |y − x| / J, velocity change
// |y − x| (x + y) / (2J).
double ramp_time(double x, double y, double J) noexcept {
  return std::abs(y - x) / J;
}
double ramp_dv(double x, double y, double J) noexcept {
  return std::abs(y - x) * (x + y) / (2.0 * J);
}
void any_ramp(Shape& s, int k, double x, double y, double J) noexcept {
  ramp(s, k, x, y, y >= x ? J : -J);
  if (y == x) s.t[static_cast<std::size_t>(k)] = 0.0;
}

// a0 → a1 (either way), hold a1 for t2, a1 → a3 (down), hold a3 for t6, a3 → af (either way).
Shape plateau_shape(const Frame& f, double a1, double t2, double a3, double t6) noexcept {
  Shape s;
  any_ramp(s, 0, f.s0.a, a1, f.J);
  hold(s, 1, t2);
  ramp(s, 2, a1, a3, -f.J);
  hold(s, 3, 0.0);
  hold(s, 4, 0.0);
  hold(s, 5, t6);
  any_ramp(s, 6, a3, f.sf.a, f.J);
  return s;
}

// Two plateaus, one at a limit: the plateau durations t2, t6 solve the duration and velocity
// equations (linear in them) for given plateau levels a1 ≥ a3.
bool two_plateau_families(const Frame& f, const Target& g) noexcept {
  const double J = f.J, A = f.A, a0 = f.s0.a, af = f.sf.a, dv = f.sf.v - f.s0.v, T = g.T;
  auto make = [&](double a1, double a3) {
    const double Rt = ramp_time(a0, a1, J) + (a1 - a3) / J + ramp_time(a3, af, J);
    const double Rv = ramp_dv(a0, a1, J) + (a1 * a1 - a3 * a3) / (2.0 * J) + ramp_dv(a3, af, J);
    const double S = T - Rt, W = dv - Rv;  // t2 + t6 = S, a1 t2 + a3 t6 = W
    const double t2 = a1 != a3 ? (W - a3 * S) / (a1 - a3) : kNaN;
    return plateau_shape(f, a1, t2, a3, S - t2);
  };
  // The free level on a quadratic grid, dense where it meets the limit level (the plateau
  // durations have a pole there).
  auto acc0 = [&](double x) { return make(A, A - 2.0 * A * x * x); };
  auto acc1 = [&](double x) { return make(-A + 2.0 * A * x * x, -A); };
  return first_root(f, g, acc0, 0.0, 1.0, 32) || first_root(f, g, acc1, 0.0, 1.0, 32);
}

// One plateau at a free level and no other: the duration equation gives the plateau duration,
// the velocity equation is then a quadratic in the other peak (root on the a1 ≥ a3 branch).
bool one_plateau_families(const Frame& f, const Target& g) noexcept {
  const double J = f.J, A = f.A, a0 = f.s0.a, af = f.sf.a, dv = f.sf.v - f.s0.v, T = g.T;
  auto late = [&](double a3) {  // a0 → a1 (up), a1 → a3 (down), hold a3, a3 → af
    const double c = J * (-(a0 * a0 + a3 * a3) / (2.0 * J) + a3 * (T - ramp_time(a3, af, J)) +
                          a3 * (a0 + a3) / J + ramp_dv(a3, af, J) - dv);
    const double a1 = a3 + std::sqrt(a3 * a3 - c);
    return plateau_shape(f, a1, 0.0, a3, T - ramp_time(a3, af, J) - (2.0 * a1 - a0 - a3) / J);
  };
  auto early = [&](double a1) {  // a0 → a1, hold a1, a1 → a3 (down), a3 → af (up)
    const double e = ramp_dv(a0, a1, J) + a1 * (T - ramp_time(a0, a1, J)) - a1 * (a1 + af) / J +
                     (a1 * a1 + af * af) / (2.0 * J) - dv;
    const double a3 = a1 - std::sqrt(a1 * a1 + J * e);
    return plateau_shape(f, a1, T - ramp_time(a0, a1, J) - (a1 + af - 2.0 * a3) / J, a3, 0.0);
  };
  return first_root(f, g, late, -A, A, 32) || first_root(f, g, early, -A, A, 32);
}

// Four ramps up-down-up-down at full jerk: for a middle level am the duration fixes a1 + a3 = S
// and the velocity a1² + a3² = Q; both branches of a1 − a3.
bool four_ramp_family(const Frame& f, const Target& g) noexcept {
  const double J = f.J, A = f.A, a0 = f.s0.a, af = f.sf.a, dv = f.sf.v - f.s0.v, T = g.T;
  for (double branch : {1.0, -1.0}) {
    auto make = [&](double am) {
      const double S = (J * T + a0 + af + 2.0 * am) / 2.0;
      const double Q = J * dv + (a0 * a0 + af * af) / 2.0 + am * am;
      const double h = branch * std::sqrt(Q / 2.0 - S * S / 4.0);
      Shape s;
      ramp(s, 0, a0, S / 2.0 + h, J);
      ramp(s, 2, S / 2.0 + h, am, -J);
      ramp(s, 4, am, S / 2.0 - h, J);
      ramp(s, 6, S / 2.0 - h, af, -J);
      return s;
    };
    if (first_root(f, g, make, -A, A, 32)) return true;
  }
  return false;
}

// Three ramps (up-down-up) with a lower jerk jr ≤ J: the duration fixes a1 − a3 = w, the
// velocity a1 + a3; the position residual is a function of jr = J x² alone.
bool reduced_jerk_family(const Frame& f, const Target& g) noexcept {
  const double a0 = f.s0.a, af = f.sf.a, dv = f.sf.v - f.s0.v, T = g.T;
  auto make = [&](double x) {
    const double jr = f.J * x * x;
    const double w = (jr * T + a0 - af) / 2.0;
    const double sum = w > 0.0 ? (jr * dv + (a0 * a0 - af * af) / 2.0) / w : kNaN;
    Shape s;
    ramp(s, 0, a0, (w + sum) / 2.0, jr);
    ramp(s, 2, (w + sum) / 2.0, (sum - w) / 2.0, -jr);
    ramp(s, 6, (sum - w) / 2.0, af, jr);
    return s;
  };
  return first_root(f, g, make, 1e-4, 1.0, 48);
}

}  // namespace

bool profile_of_duration(const Frame& f, double T, const KinematicState& s0,
                         const KinematicState& sf, const StateLimits& l,
                         JerkProfile& out) noexcept {
  const Target g{s0, sf, l, T, out};
  // The cruise family (it covers both directions) first: it is the one that succeeds for all
  // but ~1 in 1000 random axes; the others cover durations close to the minimum. Of those,
  // two plateaus is the common one (2 in 2000 axes of jerk_states_seed1_1000), so it comes
  // before the fine pass over the cruise levels.
  if (f.d > 0.0 && cruise_family(f, g, false)) return true;
  if (two_plateau_families(f, g)) return true;
  if (f.d > 0.0 && cruise_family(f, g, true)) return true;
  return one_plateau_families(f, g) || four_ramp_family(f, g) || reduced_jerk_family(f, g);
}

}  // namespace detail

Status StateAxis::plan_duration(double T) noexcept {
  if (!valid_) {
    verdict_ = JerkVerdict::InvalidInput;
    return Status::InvalidInput;
  }
  if (!std::isfinite(T)) {
    verdict_ = JerkVerdict::InvalidInput;
    return Status::InvalidInput;
  }
  const double tol = 1e-12 * (1.0 + T), t_brake = brake_.duration();
  for (int i = 0; i < n_cand_; ++i) {  // an extremal of exactly this duration
    if (std::abs(t_brake + cand_[static_cast<std::size_t>(i)].duration() - T) <= tol) {
      profile_ = cand_[static_cast<std::size_t>(i)];
      verdict_ = JerkVerdict::Ok;
      return Status::Ok;
    }
  }
  if (!duration_feasible(T)) {
    verdict_ = JerkVerdict::DurationBlocked;
    return Status::InvalidInput;
  }
  JerkProfile pr;
  for (double d : {1.0, -1.0}) {
    const Frame f = detail::make_frame(d, main_start_, target_, limits_);
    if (detail::profile_of_duration(f, T - t_brake, main_start_, target_, limits_, pr)) {
      profile_ = pr;
      verdict_ = JerkVerdict::Ok;
      return Status::Ok;
    }
  }
  verdict_ = JerkVerdict::NoProfileFound;
  return Status::NumericalFailure;
}

bool StateAxis::scaled_profile(const JerkProfile& reference, double scale,
                               JerkProfile& out) const noexcept {
  if (!valid_) return false;
  out = reference;
  for (double& j : out.j) j *= scale;
  out.integrate(main_start_);
  return detail::check_profile(out, target_, limits_);
}

bool StateAxis::adopt_scaled(const JerkProfile& reference, double scale) noexcept {
  JerkProfile pr;
  if (!scaled_profile(reference, scale, pr)) return false;
  profile_ = pr;
  return true;
}

Status StateTrajectory::plan(const std::array<KinematicState, 3>& start,
                             const std::array<KinematicState, 3>& target, const StateLimits& limits,
                             Synchronization sync) noexcept {
  return plan(start, target, std::array<StateLimits, 3>{limits, limits, limits}, sync);
}

namespace {

// The smallest duration ≥ the longest minimum that no axis blocks: the longest minimum or the
// end of a blocked interval (Berscheid & Kröger 2021, step 2 of the synchronisation).
double synchronised_duration(const std::array<StateAxis, 3>& axes, double t_max) noexcept {
  std::array<double, 7> cand{};
  int n = 0;
  cand[static_cast<std::size_t>(n++)] = t_max;
  for (const auto& ax : axes) {
    for (int i = 0; i < ax.blocked_count(); ++i) {
      if (ax.blocked(i).end > t_max) cand[static_cast<std::size_t>(n++)] = ax.blocked(i).end;
    }
  }
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const double T = cand[static_cast<std::size_t>(i)];
    bool ok = T < best;
    for (const auto& ax : axes) ok = ok && ax.duration_feasible(T);
    if (ok) best = T;
  }
  return best;  // infinite only if some axis's duration set is bounded (frozen acceleration)  //
                // every axis's own duration set is closed
}

}  // namespace

Status StateTrajectory::plan(const std::array<KinematicState, 3>& start,
                             const std::array<KinematicState, 3>& target,
                             const std::array<StateLimits, 3>& limits,
                             Synchronization sync) noexcept {
  valid_ = skipped_block_ = phase_sync_ = false;
  failed_axis_ = -1;
  double t_max = 0.0;
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const Status st = axes_[i].plan(start[i], target[i], limits[i]);
    if (st != Status::Ok) {
      verdict_ = axes_[i].verdict();
      failed_axis_ = k;
      return st;
    }
    if (k == 0 || axes_[i].minimum_duration() > t_max) {
      t_max = axes_[i].minimum_duration();
      limiting_axis_ = k;
    }
  }
  duration_ = t_max;
  if (sync != Synchronization::None) {
    duration_ = synchronised_duration(axes_, t_max);
    if (!std::isfinite(duration_)) {
      verdict_ = JerkVerdict::DurationBlocked;
      return Status::PrimalInfeasible;
    }
    skipped_block_ = duration_ > t_max;
    for (int k = 0; k < 3; ++k) {
      const Status st = axes_[static_cast<std::size_t>(k)].plan_duration(duration_);
      if (st != Status::Ok) {
        verdict_ = axes_[static_cast<std::size_t>(k)].verdict();
        failed_axis_ = k;
        return st;
      }
    }
    if (sync == Synchronization::Phase) phase_sync_ = try_phase_sync();
  }
  verdict_ = JerkVerdict::Ok;
  valid_ = true;
  return Status::Ok;
}

// Collinear inputs: (Δp, v0, vf, a0, af) of every axis a multiple λ of the limiting axis's.
// Every axis then runs the limiting profile times λ, if that meets its own limits.
bool StateTrajectory::try_phase_sync() noexcept {
  for (const auto& ax : axes_) {
    if (ax.brake_duration() > 0.0) return false;  // a brake is no scaled copy of another
  }
  const auto& ref = axes_[static_cast<std::size_t>(limiting_axis_)];
  auto data = [](const StateAxis& ax) {
    return std::array<double, 5>{ax.target().p - ax.start().p, ax.start().v, ax.target().v,
                                 ax.start().a, ax.target().a};
  };
  const auto r = data(ref);
  double rr = 0.0;
  for (double x : r) rr += x * x;
  if (rr == 0.0) return false;
  std::array<double, 3> lambda{};
  for (int k = 0; k < 3; ++k) {
    const auto d = data(axes_[static_cast<std::size_t>(k)]);
    double dr = 0.0, dd = 0.0;
    for (std::size_t i = 0; i < 5; ++i) {
      dr += d[i] * r[i];
      dd += d[i] * d[i];
    }
    const double l = dr / rr;
    double res = 0.0;
    for (std::size_t i = 0; i < 5; ++i) res += (d[i] - l * r[i]) * (d[i] - l * r[i]);
    if (res > 1e-24 * (dd + rr)) return false;
    lambda[static_cast<std::size_t>(k)] = l;
  }
  std::array<JerkProfile, 3> scaled{};
  for (int k = 0; k < 3; ++k) {  // all or none
    const auto i = static_cast<std::size_t>(k);
    if (!axes_[i].scaled_profile(ref.profile(), lambda[i], scaled[i])) return false;
  }
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>(k);
    axes_[i].adopt_scaled(ref.profile(), lambda[i]);
  }
  return true;
}

Status StateTrajectory::evaluate(double t, Vector3& p, Vector3& v, Vector3& a,
                                 Vector3& j) const noexcept {
  if (!valid_ || std::isnan(t)) return Status::InvalidInput;
  for (int k = 0; k < 3; ++k) {
    AxisState s;
    axes_[static_cast<std::size_t>(k)].evaluate(t, s);
    p(k) = s.p;
    v(k) = s.v;
    a(k) = s.a;
    j(k) = s.j;
  }
  return Status::Ok;
}

}  // namespace trackmpc::multicopter
