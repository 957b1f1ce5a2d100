#include "trackmpc/multicopter/jerk_limited.hpp"

#include <algorithm>
#include <cmath>

namespace trackmpc::multicopter {

namespace {

bool positive_finite(double x) noexcept {
  return std::isfinite(x) && x > 0.0;
}

bool valid_limits(const JerkLimits& l) noexcept {
  return positive_finite(l.v_max) && positive_finite(l.a_max) && positive_finite(l.j_max);
}

// Segment durations of the minimum-time rest-to-rest motion over a distance D > 0.
// Cases (each symmetric: acceleration phase, cruise, mirrored deceleration phase):
//  1. the velocity limit is reached: the acceleration phase reaches V with (t_j, t_a), where
//     t_a > 0 iff V·J > A² (A is then reached too); cruise for the remaining distance;
//  2. V is not reached but A is: peak velocity v_p solves v_p (A/J + v_p/A) = D;
//  3. neither: pure jerk segments, D = 2 J t_j³.
// The acceleration phase from rest to v_p has a point-symmetric velocity, so it covers
// v_p (2 t_j + t_a) / 2; accelerating and decelerating cover v_p (2 t_j + t_a).
std::array<double, 7> optimal_segments(double D, const JerkLimits& l) noexcept {
  const double V = l.v_max, A = l.a_max, J = l.j_max;
  double tj = 0.0, ta = 0.0, tv = 0.0;
  if (V * J >= A * A) {
    tj = A / J;
    ta = V / A - tj;
  } else {
    tj = std::sqrt(V / J);
  }
  const double d_cruise = V * (2.0 * tj + ta);  // distance to reach V and stop again
  if (D >= d_cruise) {
    tv = (D - d_cruise) / V;
  } else {
    tj = std::cbrt(D / (2.0 * J));  // case 3 unless its peak acceleration J t_j exceeds A
    ta = 0.0;
    if (J * tj > A) {
      tj = A / J;
      const double r = A / J;
      // v_p² / A + v_p r − D = 0, the positive root in a cancellation-free form.
      const double vp = 2.0 * D / (r + std::sqrt(r * r + 4.0 * D / A));
      ta = std::max(0.0, vp / A - r);
    }
  }
  return {tj, ta, tj, tv, tj, ta, tj};
}

}  // namespace

Status JerkLimitedAxis::plan(double p0, double p1, const JerkLimits& limits) noexcept {
  valid_ = false;
  if (!std::isfinite(p0) || !std::isfinite(p1) || !valid_limits(limits))
    return Status::InvalidInput;
  p0_ = p0;
  p1_ = p1;
  const double D = std::abs(p1 - p0);
  const double s = p1 >= p0 ? 1.0 : -1.0;
  dt_ = D > 0.0 ? optimal_segments(D, limits) : std::array<double, 7>{};
  const double J = s * limits.j_max;
  jerk_ = {J, 0.0, -J, 0.0, -J, 0.0, J};
  t0_[0] = 0.0;
  p_[0] = p0;
  v_[0] = 0.0;
  a_[0] = 0.0;
  for (std::size_t k = 0; k < 7; ++k) {  // exact integration of piecewise-constant jerk
    const double h = dt_[k], j = jerk_[k];
    t0_[k + 1] = t0_[k] + h;
    p_[k + 1] = p_[k] + h * (v_[k] + h * (a_[k] / 2.0 + h * j / 6.0));
    v_[k + 1] = v_[k] + h * (a_[k] + h * j / 2.0);
    a_[k + 1] = a_[k] + h * j;
  }
  t_opt_ = t0_[7];
  duration_ = t_opt_;
  scale_ = 1.0;
  valid_ = true;
  return Status::Ok;
}

Status JerkLimitedAxis::stretch(double duration) noexcept {
  if (!valid_ || !std::isfinite(duration) || duration < t_opt_ * (1.0 - 1e-12)) {
    return Status::InvalidInput;
  }
  duration_ = std::max(duration, t_opt_);
  scale_ = duration_ > 0.0 ? t_opt_ / duration_ : 1.0;
  return Status::Ok;
}

Status JerkLimitedAxis::evaluate(double t, AxisState& out) const noexcept {
  if (!valid_ || std::isnan(t)) return Status::InvalidInput;
  if (t <= 0.0) {
    out = {p0_, 0.0, 0.0, 0.0};
    return Status::Ok;
  }
  if (t >= duration_) {
    out = {p1_, 0.0, 0.0, 0.0};  // the integrated end equals p1 up to rounding: report p1
    return Status::Ok;
  }
  // Time-optimal profile time τ = k t; derivatives of q(k t) carry k, k², k³.
  const double tau = scale_ * t;
  std::size_t k = 0;
  while (k < 6 && tau >= t0_[k + 1]) ++k;
  const double h = tau - t0_[k], j = jerk_[k];
  const double q = p_[k] + h * (v_[k] + h * (a_[k] / 2.0 + h * j / 6.0));
  const double dq = v_[k] + h * (a_[k] + h * j / 2.0);
  const double ddq = a_[k] + h * j;
  const double c = scale_;
  out = {q, c * dq, c * c * ddq, c * c * c * j};
  return Status::Ok;
}

Status JerkLimitedTrajectory::plan(const Vector3& p0, const Vector3& p1,
                                   const std::array<JerkLimits, 3>& limits) noexcept {
  valid_ = false;
  double longest = 0.0;
  int arg = 0;
  for (int k = 0; k < 3; ++k) {
    const Status st =
        axes_[static_cast<std::size_t>(k)].plan(p0(k), p1(k), limits[static_cast<std::size_t>(k)]);
    if (st != Status::Ok) return st;
    const double T = axes_[static_cast<std::size_t>(k)].minimum_duration();
    if (T > longest) {
      longest = T;
      arg = k;
    }
  }
  for (auto& axis : axes_) axis.stretch(longest);  // cannot fail: longest ≥ each minimum
  duration_ = longest;
  limiting_axis_ = arg;
  valid_ = true;
  return Status::Ok;
}

Status JerkLimitedTrajectory::plan(const Vector3& p0, const Vector3& p1,
                                   const JerkLimits& limits) noexcept {
  return plan(p0, p1, std::array<JerkLimits, 3>{limits, limits, limits});
}

Status JerkLimitedTrajectory::evaluate(double t, Vector3& p, Vector3& v, Vector3& a,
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
