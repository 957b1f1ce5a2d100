// The brake pre-trajectory of the jerk-limited motion between arbitrary states
// (include/trackmpc/multicopter/jerk_limited_state.hpp): a start state outside the limits
// (|a0| > a_max, v0 outside [v_min, v_max], or a velocity that must leave them while the
// acceleration is brought to zero) is first brought inside by at most two phases, full jerk
// against the violation and then a hold of the acceleration at its limit (Berscheid & Kröger,
// RSS 2021, section on braking: "the state is brought back within the limits as fast as
// possible"); the time-optimal profile starts where the brake ends. The derivation of every
// duration is in docs/multicopter_trajectories.md.
#include <algorithm>
#include <cmath>

#include "multicopter/jerk_limited_detail.hpp"

namespace trackmpc::multicopter::detail {

namespace {

// A few ulp of the time scale: each brake phase ends this much past the point where the state
// is exactly on its limit, so that rounding leaves it inside.
constexpr double kBrakeEps = 2.2e-14;

// The brake in the frame where the violation is at the upper limits (the velocity above v_max,
// or the acceleration above +A): jerk −J for t[0], then jerk 0 for t[1].
struct BrakePhases {
  double t0 = 0.0, t1 = 0.0;
};

double velocity_after(double v, double a, double jerk, double t) noexcept {
  return v + t * (a + jerk * t / 2.0);
}

// The velocity is above v_max or will pass it: jerk −J until the velocity is back at v_max (the
// later crossing of v(t) = v0 + a0 t − J t²/2) or, if earlier, until bringing the acceleration
// back to zero would just reach v_min; if the acceleration reaches −A first, hold −A until the
// same two conditions with a constant acceleration.
BrakePhases velocity_brake(double v0, double a0, double v_max, double v_min, double A,
                           double J) noexcept {
  BrakePhases b;
  const double t_to_a_min = (a0 + A) / J;
  const double t_to_v_max = a0 / J + std::sqrt(std::max(a0 * a0 + 2.0 * J * (v0 - v_max), 0.0)) / J;
  // v(t) − a(t)²/(2J) = v_min with a(t) = a0 − J t: (t − a0/J)² J = v0 + a0²/(2J) − v_min.
  const double t_to_v_min = a0 / J + std::sqrt(std::max(a0 * a0 / 2.0 + J * (v0 - v_min), 0.0)) / J;
  const double t_v = std::min(t_to_v_max, t_to_v_min);
  if (t_to_a_min < t_v) {
    const double v_at = velocity_after(v0, a0, -J, t_to_a_min);
    b.t0 = std::max(t_to_a_min - kBrakeEps, 0.0);
    b.t1 = std::max(std::min((v_at - v_max) / A, (v_at - v_min) / A - A / (2.0 * J)), 0.0);
  } else {
    b.t0 = std::max(t_v - kBrakeEps, 0.0);
  }
  return b;
}

// The acceleration is above +A: jerk −J down to +A; if bringing it to zero from there would
// still pass v_max, the velocity brake instead; if the velocity is below v_min at +A, hold +A
// until it reaches v_min or, if earlier, until bringing the acceleration to zero would just
// reach v_max.
BrakePhases acceleration_brake(double v0, double a0, double v_max, double v_min, double A,
                               double J) noexcept {
  const double t_to_a_max = (a0 - A) / J;
  if (v0 + a0 * a0 / (2.0 * J) > v_max) return velocity_brake(v0, a0, v_max, v_min, A, J);
  BrakePhases b;
  b.t0 = t_to_a_max + kBrakeEps;
  const double v_at = velocity_after(v0, a0, -J, t_to_a_max);
  if (v_at < v_min) {
    b.t1 = std::max(std::min((v_min - v_at) / A, (v_max - v_at) / A - A / (2.0 * J)), 0.0);
  }
  return b;
}

// With a small jerk the velocity may have to pass a limit whatever is done (the brake then
// stops where bringing the acceleration to zero reaches the opposite limit): it is still outside
// but returning, and every continuation within the limits must keep the full jerk that brings
// the acceleration to zero (less would pass the opposite limit). That ramp continues until the
// velocity enters the limits (the first root of v + a τ ± J τ²/2 = limit), then the state is
// inside.
void enter_velocity_limits(JerkProfile& out, const KinematicState& s0,
                           const StateLimits& l) noexcept {
  const double v = out.v[7], a = out.a[7], J = l.j_max;
  double limit = 0.0, sign = 0.0;
  if (v > l.v_max && a < 0.0) {
    limit = l.v_max;
    sign = 1.0;  // jerk +J, a rises to 0 while v falls to the limit
  } else if (v < l.v_min && a > 0.0) {
    limit = l.v_min;
    sign = -1.0;
  } else {
    return;
  }
  // sign J τ²/2 + a τ + (v − limit) = 0, the root before a reaches zero (τ ≤ |a| / J).
  const double disc = a * a - 2.0 * sign * J * (v - limit);
  if (disc < 0.0) return;  // the velocity does not return: the caller reports the start
  const double tau = (-sign * a - std::sqrt(disc)) / J;
  out.t[2] = std::min(std::max(tau, 0.0) + kBrakeEps, std::abs(a) / J);
  out.j[2] = sign * J;
  out.integrate(s0);
}

}  // namespace

bool brake_profile(const KinematicState& s0, const StateLimits& l, JerkProfile& out) noexcept {
  out = JerkProfile{};
  out.integrate(s0);
  const double J = l.j_max, A = l.a_max, v0 = s0.v, a0 = s0.a;
  if (J == 0.0 || A == 0.0) return false;      // nothing can be braked (the caller reports it)
  const double to_zero = a0 * a0 / (2.0 * J);  // |Δv| while a is brought to zero at full jerk
  double d = 0.0;
  BrakePhases b;
  if (a0 > A) {
    d = 1.0;
    b = acceleration_brake(v0, a0, l.v_max, l.v_min, A, J);
  } else if (a0 < -A) {
    d = -1.0;
    b = acceleration_brake(-v0, -a0, -l.v_min, -l.v_max, A, J);
  } else if ((v0 > l.v_max && v0 - to_zero > l.v_min) || (a0 > 0.0 && v0 + to_zero > l.v_max)) {
    d = 1.0;
    b = velocity_brake(v0, a0, l.v_max, l.v_min, A, J);
  } else if ((v0 < l.v_min && v0 + to_zero < l.v_max) || (a0 < 0.0 && v0 - to_zero < l.v_min)) {
    d = -1.0;
    b = velocity_brake(-v0, -a0, -l.v_min, -l.v_max, A, J);
  } else {
    return false;
  }
  out.t[0] = b.t0;
  out.j[0] = -d * J;
  out.t[1] = b.t1;
  out.integrate(s0);
  enter_velocity_limits(out, s0, l);
  return true;
}

}  // namespace trackmpc::multicopter::detail
