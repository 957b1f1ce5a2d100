#include "trackmpc/multicopter/motion_primitive.hpp"

#include <cmath>

namespace trackmpc::multicopter {

EndState EndState::full(const Vector3& p, const Vector3& v, const Vector3& a) noexcept {
  return with_mask(p, v, a, fix::all);
}

EndState EndState::position_velocity(const Vector3& p, const Vector3& v) noexcept {
  return with_mask(p, v, Vector3::Zero(), fix::position | fix::velocity);
}

EndState EndState::position_only(const Vector3& p) noexcept {
  return with_mask(p, Vector3::Zero(), Vector3::Zero(), fix::position);
}

EndState EndState::stop(bool zero_acceleration) noexcept {
  return with_mask(
      Vector3::Zero(), Vector3::Zero(), Vector3::Zero(),
      zero_acceleration ? std::uint8_t(fix::velocity | fix::acceleration) : fix::velocity);
}

EndState EndState::with_mask(const Vector3& p, const Vector3& v, const Vector3& a,
                             std::uint8_t mask) noexcept {
  EndState e;
  e.position = p;
  e.velocity = v;
  e.acceleration = a;
  e.fixed = {mask, mask, mask};
  return e;
}

namespace {

// Per-axis closed forms of theory.md F.1 (Mueller et al. 2015, Sec. III and the appendix's
// partially-free cases). dp, dv, da are the end-state errors of the jerk-free motion:
//   Δp = p_f − p0 − v0 T − a0 T²/2,  Δv = v_f − v0 − a0 T,  Δa = a_f − a0.
// A free component's difference is never read (it may be NaN).
inline void solve_axis(std::uint8_t mask, double dp, double dv, double da, double T, double& a,
                       double& b, double& c) noexcept {
  const double T2 = T * T, T3 = T2 * T;
  switch (mask) {
    case fix::all: {  // [[720, −360T, 60T²], [−360T, 168T², −24T³], [60T², −24T³, 3T⁴]] / T⁵
      const double i5 = 1.0 / (T3 * T2);
      a = (720.0 * dp - 360.0 * T * dv + 60.0 * T2 * da) * i5;
      b = (-360.0 * T * dp + 168.0 * T2 * dv - 24.0 * T3 * da) * i5;
      c = (60.0 * T2 * dp - 24.0 * T3 * dv + 3.0 * T3 * T * da) * i5;
      return;
    }
    case fix::position | fix::velocity: {
      const double i5 = 1.0 / (T3 * T2);
      a = (320.0 * dp - 120.0 * T * dv) * i5;
      b = (-200.0 * T * dp + 72.0 * T2 * dv) * i5;
      c = (40.0 * T2 * dp - 12.0 * T3 * dv) * i5;
      return;
    }
    case fix::position | fix::acceleration: {
      const double i5 = 0.5 / (T3 * T2);
      a = (90.0 * dp - 15.0 * T2 * da) * i5;
      b = (-90.0 * T * dp + 15.0 * T3 * da) * i5;
      c = (30.0 * T2 * dp - 3.0 * T3 * T * da) * i5;
      return;
    }
    case fix::velocity | fix::acceleration: {
      const double i3 = 1.0 / T3;
      a = 0.0;
      b = (6.0 * T * da - 12.0 * dv) * i3;
      c = (-2.0 * T2 * da + 6.0 * T * dv) * i3;
      return;
    }
    case fix::position: {
      const double i3 = 1.0 / T3;
      a = 20.0 * dp * i3 / T2;
      b = -20.0 * dp * i3 / T;
      c = 10.0 * dp * i3;
      return;
    }
    case fix::velocity:
      a = 0.0;
      b = -3.0 * dv / T3;
      c = 3.0 * dv / T2;
      return;
    case fix::acceleration:
      a = 0.0;
      b = 0.0;
      c = da / T;
      return;
    default:  // nothing fixed: zero jerk is optimal (and J = 0)
      a = b = c = 0.0;
      return;
  }
}

}  // namespace

Status MotionPrimitive::generate(const Vector3& p0, const Vector3& v0, const Vector3& a0,
                                 const EndState& end, double T) noexcept {
  valid_ = false;
  // Validate without branching per component: a NaN/Inf anywhere makes the sum non-finite.
  double check = 0.0 * (p0.sum() + v0.sum() + a0.sum());
  for (int k = 0; k < 3; ++k) {
    const std::uint8_t m = end.fixed[k];
    if (m > fix::all) return Status::InvalidInput;
    if (m & fix::position) check += 0.0 * end.position[k];
    if (m & fix::velocity) check += 0.0 * end.velocity[k];
    if (m & fix::acceleration) check += 0.0 * end.acceleration[k];
  }
  if (!(check == 0.0) || !(T > 0.0) || !std::isfinite(T)) return Status::InvalidInput;

  p0_ = p0;
  v0_ = v0;
  a0_ = a0;
  T_ = T;
  const double T2 = T * T, T3 = T2 * T;
  for (int k = 0; k < 3; ++k) {
    const double dp = end.position[k] - p0[k] - v0[k] * T - 0.5 * a0[k] * T2;
    const double dv = end.velocity[k] - v0[k] - a0[k] * T;
    const double da = end.acceleration[k] - a0[k];
    double a, b, c;
    solve_axis(end.fixed[k], dp, dv, da, T, a, b, c);
    alpha_[k] = a;
    beta_[k] = b;
    gamma_[k] = c;
    // (1/T)∫₀ᵀ (αt²/2 + βt + γ)² dt, expanded (theory F.1).
    cost_[k] = c * c + b * c * T + b * b * T2 / 3.0 + a * c * T2 / 3.0 + a * b * T3 / 4.0 +
               a * a * T2 * T2 / 20.0;
  }
  // A finite input can still overflow (T tiny): report rather than hand out Inf.
  if (!std::isfinite(cost_[0] + cost_[1] + cost_[2])) return Status::InvalidInput;
  valid_ = true;
  return Status::Ok;
}

}  // namespace trackmpc::multicopter
