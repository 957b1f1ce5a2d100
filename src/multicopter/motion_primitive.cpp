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

// Per-axis closed forms of theory.md F.1 (Mueller et al. 2015, Sec. III and the partially
// free cases). dp, dv, da are the end-state errors of the jerk-free motion:
//   Δp = p_f − p0 − v0 T − a0 T²/2,  Δv = v_f − v0 − a0 T,  Δa = a_f − a0,
// and i[n] = T⁻ⁿ (one division per primitive, not per axis). A free component's difference is
// never read (it may be NaN).
inline void solve_axis(std::uint8_t mask, double dp, double dv, double da, const double* i,
                       double& a, double& b, double& c) noexcept {
  switch (mask) {
    case fix::all:  // T⁻⁵ [[720, −360T, 60T²], [−360T, 168T², −24T³], [60T², −24T³, 3T⁴]]
      a = 720.0 * dp * i[5] - 360.0 * dv * i[4] + 60.0 * da * i[3];
      b = -360.0 * dp * i[4] + 168.0 * dv * i[3] - 24.0 * da * i[2];
      c = 60.0 * dp * i[3] - 24.0 * dv * i[2] + 3.0 * da * i[1];
      return;
    case fix::position | fix::velocity:
      a = 320.0 * dp * i[5] - 120.0 * dv * i[4];
      b = -200.0 * dp * i[4] + 72.0 * dv * i[3];
      c = 40.0 * dp * i[3] - 12.0 * dv * i[2];
      return;
    case fix::position | fix::acceleration:
      a = 45.0 * dp * i[5] - 7.5 * da * i[3];
      b = -45.0 * dp * i[4] + 7.5 * da * i[2];
      c = 15.0 * dp * i[3] - 1.5 * da * i[1];
      return;
    case fix::velocity | fix::acceleration:
      a = 0.0;
      b = 6.0 * da * i[2] - 12.0 * dv * i[3];
      c = -2.0 * da * i[1] + 6.0 * dv * i[2];
      return;
    case fix::position:
      a = 20.0 * dp * i[5];
      b = -20.0 * dp * i[4];
      c = 10.0 * dp * i[3];
      return;
    case fix::velocity:
      a = 0.0;
      b = -3.0 * dv * i[3];
      c = 3.0 * dv * i[2];
      return;
    case fix::acceleration:
      a = 0.0;
      b = 0.0;
      c = da * i[1];
      return;
    default:  // nothing fixed: zero jerk is optimal (and J = 0)
      a = b = c = 0.0;
      return;
  }
}

// (1/T)∫₀ᵀ (αt²/2 + βt + γ)² dt = γ² + βγT + (β² + αγ)T²/3 + αβT³/4 + α²T⁴/20 (theory F.1),
// in Horner form with the divisions turned into products.
inline double axis_cost_of(double a, double b, double c, double T) noexcept {
  constexpr double kThird = 1.0 / 3.0;
  return c * c +
         T * (b * c + T * ((b * b + a * c) * kThird + T * (0.25 * a * b + 0.05 * T * a * a)));
}

// Validation with one test: 0·x is 0 for finite x and NaN otherwise, so a NaN/Inf in any
// initial or fixed final component makes the sum non-zero (free components are ignored).
bool finite_inputs(const Vector3& p0, const Vector3& v0, const Vector3& a0, const EndState& end,
                   double T) noexcept {
  const std::uint8_t m0 = end.fixed[0];
  double check = 0.0 * (p0.sum() + v0.sum() + a0.sum());
  if (m0 == end.fixed[1] && m0 == end.fixed[2]) {
    if (m0 & fix::position) check += 0.0 * end.position.sum();
    if (m0 & fix::velocity) check += 0.0 * end.velocity.sum();
    if (m0 & fix::acceleration) check += 0.0 * end.acceleration.sum();
  } else {
    for (int k = 0; k < 3; ++k) {
      const std::uint8_t m = end.fixed[k];
      if (m & fix::position) check += 0.0 * end.position[k];
      if (m & fix::velocity) check += 0.0 * end.velocity[k];
      if (m & fix::acceleration) check += 0.0 * end.acceleration[k];
    }
  }
  return check == 0.0 && T > 0.0 && std::isfinite(T);
}

// 1/T^n for n = 0..5 (one division).
inline void inverse_powers(double T, double inv[6]) noexcept {
  inv[0] = 1.0;
  inv[1] = 1.0 / T;
  for (int n = 2; n < 6; ++n) inv[n] = inv[n - 1] * inv[1];
}

}  // namespace

void MotionPrimitive::invalidate() noexcept {
  p0_ = v0_ = a0_ = alpha_ = beta_ = gamma_ = Vector3::Constant(kNaN);
  cost_ = {kNaN, kNaN, kNaN};
  T_ = 0.0;
  valid_ = false;
}

// The members are written once, on success (the failure paths invalidate()): generation is
// called millions of times per second by the replanner, and a primitive's worth of NaN stores
// before every solve cost about a twentieth of its time.
//
// Uniform masks that fix the position (modes A, B, C of the benchmark) skip the separate
// input validation: every initial component and every fixed final one enters Δp (or Δv, Δa) with
// a non-zero weight, so a NaN or Inf among them makes the cost NaN or +Inf, and one
// isfinite() of the summed cost (needed anyway against overflow) rejects it.
template <std::uint8_t M>
Status MotionPrimitive::generate_uniform(const Vector3& p0, const Vector3& v0, const Vector3& a0,
                                         const EndState& end, double T) noexcept {
  if (!(T > 0.0) || !std::isfinite(T)) {
    invalidate();
    return Status::InvalidInput;
  }
  const double T2 = T * T;
  double inv[6];
  inverse_powers(T, inv);
  double a[3], b[3], c[3], cost[3];
  for (int k = 0; k < 3; ++k) {
    const double dp = end.position[k] - p0[k] - v0[k] * T - 0.5 * a0[k] * T2;
    const double dv = (M & fix::velocity) ? end.velocity[k] - v0[k] - a0[k] * T : 0.0;
    const double da = (M & fix::acceleration) ? end.acceleration[k] - a0[k] : 0.0;
    solve_axis(M, dp, dv, da, inv, a[k], b[k], c[k]);
    cost[k] = axis_cost_of(a[k], b[k], c[k], T);
  }
  if (!std::isfinite(cost[0] + cost[1] + cost[2])) {
    invalidate();
    return Status::InvalidInput;
  }
  store(p0, v0, a0, T, a, b, c, cost);
  return Status::Ok;
}

void MotionPrimitive::store(const Vector3& p0, const Vector3& v0, const Vector3& a0, double T,
                            const double* a, const double* b, const double* c,
                            const double* cost) noexcept {
  p0_ = p0;
  v0_ = v0;
  a0_ = a0;
  T_ = T;
  for (int k = 0; k < 3; ++k) {
    alpha_[k] = a[k];
    beta_[k] = b[k];
    gamma_[k] = c[k];
    cost_[k] = cost[k];
  }
  valid_ = true;
}

Status MotionPrimitive::generate(const Vector3& p0, const Vector3& v0, const Vector3& a0,
                                 const EndState& end, double T) noexcept {
  const std::uint8_t m0 = end.fixed[0], m1 = end.fixed[1], m2 = end.fixed[2];
  if (m0 == m1 && m1 == m2) {
    switch (m0) {
      case fix::all: return generate_uniform<fix::all>(p0, v0, a0, end, T);
      case fix::position | fix::velocity:
        return generate_uniform<fix::position | fix::velocity>(p0, v0, a0, end, T);
      case fix::position | fix::acceleration:
        return generate_uniform<fix::position | fix::acceleration>(p0, v0, a0, end, T);
      case fix::position: return generate_uniform<fix::position>(p0, v0, a0, end, T);
      default: break;
    }
  }
  if ((m0 | m1 | m2) > fix::all || !finite_inputs(p0, v0, a0, end, T)) {
    invalidate();
    return Status::InvalidInput;
  }
  const double T2 = T * T;
  double inv[6];
  inverse_powers(T, inv);
  double a[3], b[3], c[3], cost[3];
  for (int k = 0; k < 3; ++k) {
    const double dp = end.position[k] - p0[k] - v0[k] * T - 0.5 * a0[k] * T2;
    const double dv = end.velocity[k] - v0[k] - a0[k] * T;
    const double da = end.acceleration[k] - a0[k];
    solve_axis(end.fixed[k], dp, dv, da, inv, a[k], b[k], c[k]);
    cost[k] = axis_cost_of(a[k], b[k], c[k], T);
  }
  // A finite input can still overflow (T tiny): report rather than hand out Inf.
  if (!std::isfinite(cost[0] + cost[1] + cost[2])) {
    invalidate();
    return Status::InvalidInput;
  }
  store(p0, v0, a0, T, a, b, c, cost);
  return Status::Ok;
}

Status MotionPrimitive::tail(double t0, MotionPrimitive& out) const noexcept {
  if (!valid_ || !(t0 >= 0.0) || !(t0 < T_)) {
    out.invalidate();
    return Status::InvalidInput;
  }
  const Vector3 p = position(t0), v = velocity(t0), a = acceleration(t0);
  out.p0_ = p;
  out.v0_ = v;
  out.a0_ = a;
  out.T_ = T_ - t0;
  // Taylor expansion of the quadratic jerk about t0.
  for (int k = 0; k < 3; ++k) {
    out.alpha_[k] = alpha_[k];
    out.beta_[k] = beta_[k] + alpha_[k] * t0;
    out.gamma_[k] = gamma_[k] + beta_[k] * t0 + 0.5 * alpha_[k] * t0 * t0;
    out.cost_[k] = axis_cost_of(out.alpha_[k], out.beta_[k], out.gamma_[k], out.T_);
  }
  out.valid_ = true;
  return Status::Ok;
}

}  // namespace trackmpc::multicopter
