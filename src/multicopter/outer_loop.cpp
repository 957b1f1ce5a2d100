#include "trackmpc/multicopter/outer_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::multicopter {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kPlanMargin = 0.8;  // the plan uses 80 % of the MPC's ranges (see limits)

void require(bool ok, const char* name, const std::string& what) {
  if (!ok) throw InvalidArgument(name, what);
}

std::string num(double v) {
  return std::to_string(v);
}

/// |g| of a gravity vector along −z (the cone rows assume z up).
double gravity_magnitude(const Vector3& gravity, const char* name) {
  require(gravity.allFinite() && gravity.z() < 0.0 &&
              std::abs(gravity.x()) + std::abs(gravity.y()) <= 1e-12 * std::abs(gravity.z()),
          name, "expected gravity along −z (z up), e.g. (0, 0, −9.81)");
  return -gravity.z();
}

/// The 9-state triple integrator with jerk input, exact ZOH over T_s (C = I, D = 0).
model::LinearModel triple_integrator(double Ts) {
  const Matrix3 I = Matrix3::Identity();
  Matrix A = Matrix::Identity(9, 9);
  A.block(0, 3, 3, 3) = Ts * I;
  A.block(0, 6, 3, 3) = 0.5 * Ts * Ts * I;
  A.block(3, 6, 3, 3) = Ts * I;
  Matrix B = Matrix::Zero(9, 3);
  B.block(0, 0, 3, 3) = Ts * Ts * Ts / 6.0 * I;
  B.block(3, 0, 3, 3) = 0.5 * Ts * Ts * I;
  B.block(6, 0, 3, 3) = Ts * I;
  return model::LinearModel(A, B, Matrix::Identity(9, 9), Matrix(), Ts);
}

/// The tilt polygon's rows on a⁺ = a + T_s j (see translational_design): K sides with normals
/// at φ_k = φ_0 + 2πk/K and apothem `radius` per unit height a⁺_z + g.
void set_tilt_rows(mpc::Constraints& z, Index K, double radius, double Ts, double g,
                   double phi0 = 0.0) {
  z.H_x = Matrix::Zero(K, 9);
  z.H_u = Matrix::Zero(K, 3);
  z.h = Vector::Constant(K, radius * g);
  for (Index k = 0; k < K; ++k) {
    const double phi = phi0 + 2.0 * kPi * static_cast<double>(k) / static_cast<double>(K);
    const Vector3 row(std::cos(phi), std::sin(phi), -radius);
    z.H_x.block<1, 3>(k, 6) = row.transpose();
    z.H_u.row(k) = Ts * row.transpose();
  }
}

/// The apothem of the regular K_f-gon with normals at φ_0 + 2πj/K_f inscribed in the K-gon of
/// apothem r (normals at 2πk/K): its vertices (angle ψ, radius ρ/cos(π/K_f)) satisfy every row
/// of the K-gon.
double inscribed_apothem(int K, double r, int K_f, double phi0) {
  double worst = 0.0;
  for (int j = 0; j < K_f; ++j) {
    const double psi = phi0 + 2.0 * kPi * (j + 0.5) / K_f;
    for (int k = 0; k < K; ++k) {
      worst = std::max(worst, std::cos(psi - 2.0 * kPi * k / K) / std::cos(kPi / K_f));
    }
  }
  return r / worst;
}

/// Z_f = Z with its tilt K-gon replaced by the larger of the inscribed K_f-gons with normals at
/// 2πj/K_f or π/K + 2πj/K_f (the latter puts its vertices on the K-gon's when K_f divides K).
void set_terminal_tilt_rows(mpc::Constraints& zf, int K, double r, int K_f, double Ts, double g) {
  const double rotated = kPi / K;
  const double r0 = inscribed_apothem(K, r, K_f, 0.0);
  const double r1 = inscribed_apothem(K, r, K_f, rotated);
  if (r1 > r0) {
    set_tilt_rows(zf, K_f, r1, Ts, g, rotated);
  } else {
    set_tilt_rows(zf, K_f, r0, Ts, g);
  }
}

}  // namespace

void TranslationalSettings::validate() const {
  require(std::isfinite(sample_time) && sample_time > 0.0, "settings.sample_time",
          "expected a finite value > 0 s, got " + num(sample_time));
  require(std::isfinite(tilt_max) && tilt_max > 0.0 && tilt_max < 0.5 * kPi, "settings.tilt_max",
          "expected a tilt limit in (0, π/2) rad, got " + num(tilt_max));
  require(std::isfinite(thrust_fraction) && thrust_fraction > 0.0 && thrust_fraction <= 1.0,
          "settings.thrust_fraction", "expected a value in (0, 1], got " + num(thrust_fraction));
  require(std::isfinite(thrust_min) && thrust_min >= 0.0, "settings.thrust_min",
          "expected a finite value >= 0 m/s² (0: automatic), got " + num(thrust_min));
  require(
      std::isfinite(body_rate_fraction) && body_rate_fraction > 0.0 && body_rate_fraction <= 1.0,
      "settings.body_rate_fraction", "expected a value in (0, 1], got " + num(body_rate_fraction));
  require(cone_facets >= 3 && cone_facets <= 64, "settings.cone_facets",
          "expected 3..64 sides of the tilt polygon, got " + std::to_string(cone_facets));
  require(terminal_cone_facets == 0 || (terminal_cone_facets >= 3 && terminal_cone_facets <= 64),
          "settings.terminal_cone_facets",
          "expected 0 (the stage polygon) or 3..64 sides of the terminal set's tilt polygon, got " +
              std::to_string(terminal_cone_facets));
  require(position_min.allFinite() && position_max.allFinite() &&
              (position_min.array() < position_max.array()).all(),
          "settings.position_min",
          "expected a finite flight volume with position_min < position_max on every axis");
  require(std::isfinite(velocity_max) && velocity_max > 0.0, "settings.velocity_max",
          "expected a finite value > 0 m/s, got " + num(velocity_max));
  require(std::isfinite(disturbance_max) && disturbance_max >= 0.0, "settings.disturbance_max",
          "expected a finite value >= 0 m/s², got " + num(disturbance_max));
}

TranslationalDesign translational_design(const Vehicle& vehicle, const TranslationalSettings& s) {
  vehicle.validate();
  s.validate();
  const double g = gravity_magnitude(vehicle.gravity, "vehicle.gravity");
  TranslationalDesign d(triple_integrator(s.sample_time));
  d.limits = vehicle;
  d.thrust_high = s.thrust_fraction * vehicle.f_max;
  d.thrust_low = s.thrust_min > 0.0 ? s.thrust_min : std::max(vehicle.f_min, 0.5 * g);
  require(d.thrust_low >= vehicle.f_min, "settings.thrust_min",
          "expected at least the vehicle's f_min = " + num(vehicle.f_min) + " m/s², got " +
              num(d.thrust_low));
  const double ceiling = d.thrust_high * std::cos(s.tilt_max);  // a_z + g <= ceiling
  require(ceiling > g && d.thrust_low < g, "settings.thrust_fraction",
          "the thrust range [f_lo, f_hi cos θ_max] = [" + num(d.thrust_low) + ", " + num(ceiling) +
              "] m/s² must contain |g| = " + num(g) + " (the vehicle must hover, also tilted)");
  const double cos_facet = std::cos(kPi / s.cone_facets);
  const double radius = std::tan(s.tilt_max) * cos_facet;  // polygon apothem per unit height
  d.acceleration_max_xy = std::tan(s.tilt_max) * ceiling;
  d.jerk_max = s.body_rate_fraction * vehicle.omega_max * d.thrust_low / std::sqrt(3.0);
  // A plan inside the MPC's own limits with a margin (kPlanMargin) for the inner loop's
  // tracking error: the measured state must stay inside Z for the QP to be feasible.
  d.limits.f_min = d.thrust_low + (1.0 - kPlanMargin) * (g - d.thrust_low);
  d.limits.f_max = g + kPlanMargin * (ceiling - g);
  d.limits.omega_max = kPlanMargin * s.body_rate_fraction * vehicle.omega_max;
  d.limits.v_max = kPlanMargin * s.velocity_max;

  Vector x_min(9), x_max(9), u_min(3), u_max(3);
  x_min << s.position_min, Vector3::Constant(-s.velocity_max), -d.acceleration_max_xy,
      -d.acceleration_max_xy, d.thrust_low - g;
  x_max << s.position_max, Vector3::Constant(s.velocity_max), d.acceleration_max_xy,
      d.acceleration_max_xy, ceiling - g;
  u_min.setConstant(-d.jerk_max);
  u_max.setConstant(d.jerk_max);
  d.constraints = mpc::Constraints::box(x_min, x_max, u_min, u_max);
  // Tilt polygon rows on the acceleration at the end of the sample, a⁺ = a + T_s j:
  // cos φ a⁺_x + sin φ a⁺_y − r (a⁺_z + g) <= 0. Writing them on a⁺ rather than on a keeps the
  // rows of stage 0 dependent on u(0): a measured a(0) a hair outside the cone (estimator
  // round-off) is steered back instead of making the QP infeasible, while a(1..N) — every
  // acceleration flown — stays inside (a(t) between two of them lies inside too: convexity).
  set_tilt_rows(d.constraints, s.cone_facets, radius, s.sample_time, g);
  // The centre (middle of the volume, at rest, hovering) proves a non-empty interior.
  Vector centre = Vector::Zero(12);
  centre.head<3>() = 0.5 * (s.position_min + s.position_max);
  d.constraints.center = centre;
  d.constraints.validate(9, 3);
  if (s.terminal_cone_facets > 0) {
    d.terminal_constraints = d.constraints;
    set_terminal_tilt_rows(d.terminal_constraints, s.cone_facets, radius, s.terminal_cone_facets,
                           s.sample_time, g);
    d.terminal_constraints.validate(9, 3);
  }

  d.disturbance.Bd = Matrix::Zero(9, 3);
  const double Ts = s.sample_time;
  d.disturbance.Bd.block(0, 0, 3, 3) = 0.5 * Ts * Ts * Matrix3::Identity();
  d.disturbance.Bd.block(3, 0, 3, 3) = Ts * Matrix3::Identity();
  d.disturbance.Dd = Matrix::Zero(9, 3);
  d.disturbance.d_max = Vector::Constant(3, s.disturbance_max);
  return d;
}

void PositionPidSettings::validate() const {
  require(std::isfinite(sample_time) && sample_time > 0.0, "settings.sample_time",
          "expected a finite value > 0 s, got " + num(sample_time));
  require(position_gain.allFinite() && (position_gain.array() >= 0.0).all(),
          "settings.position_gain", "expected finite gains >= 0");
  require(velocity_gain.allFinite() && (velocity_gain.array() >= 0.0).all(),
          "settings.velocity_gain", "expected finite gains >= 0");
  require(velocity_integral.allFinite() && (velocity_integral.array() >= 0.0).all(),
          "settings.velocity_integral", "expected finite gains >= 0");
  require(velocity_derivative.allFinite() && (velocity_derivative.array() >= 0.0).all(),
          "settings.velocity_derivative", "expected finite gains >= 0");
  require(std::isfinite(velocity_max) && velocity_max > 0.0, "settings.velocity_max",
          "expected a finite value > 0 m/s, got " + num(velocity_max));
  require(std::isfinite(integral_max) && integral_max >= 0.0, "settings.integral_max",
          "expected a finite value >= 0 m/s², got " + num(integral_max));
  require(std::isfinite(tilt_max) && tilt_max > 0.0 && tilt_max < 0.5 * kPi, "settings.tilt_max",
          "expected a tilt limit in (0, π/2) rad, got " + num(tilt_max));
  const double g = gravity_magnitude(gravity, "settings.gravity");
  require(std::isfinite(thrust_low) && thrust_low >= 0.0 && thrust_low < g, "settings.thrust_low",
          "expected 0 <= f_lo < |g|, got " + num(thrust_low));
  require(std::isfinite(thrust_high) && thrust_high * std::cos(tilt_max) > g,
          "settings.thrust_high", "expected f_hi cos θ_max > |g|, got f_hi = " + num(thrust_high));
  require(std::isfinite(jerk_max), "settings.jerk_max", "expected a finite value");
}

PositionPid::PositionPid(const PositionPidSettings& settings) : settings_(settings) {
  settings_.validate();
  result_.u = Vector::Zero(3);
  result_.x_s = Vector::Zero(9);
  result_.u_s = Vector::Zero(3);
  result_.y_s = Vector::Zero(9);
  result_.x_pred = Matrix::Zero(9, 1);
  result_.u_pred = Matrix::Zero(3, 0);
  result_.status = Status::NotSetUp;
}

void PositionPid::reset() noexcept {
  integral_.setZero();
  previous_error_.setZero();
  primed_ = false;
}

void PositionPid::limit_acceleration(Vector3& a_sp) const noexcept {
  // PX4's order: the vertical thrust first, then the horizontal part within the tilt limit
  // and what is left of the thrust (here: the thrust magnitude).
  const double g = -settings_.gravity.z();
  double h = a_sp.z() + g;  // vertical thrust per mass
  h = std::clamp(h, settings_.thrust_low, settings_.thrust_high * std::cos(settings_.tilt_max));
  double lateral_max = std::tan(settings_.tilt_max) * h;
  lateral_max = std::min(
      lateral_max, std::sqrt(std::max(0.0, settings_.thrust_high * settings_.thrust_high - h * h)));
  const double lateral = std::hypot(a_sp.x(), a_sp.y());
  if (lateral > lateral_max && lateral > 0.0) {
    a_sp.x() *= lateral_max / lateral;
    a_sp.y() *= lateral_max / lateral;
  }
  a_sp.z() = h - g;
}

const mpc::ControlResult& PositionPid::control(const VectorCRef& x, const MatrixCRef& r,
                                               const VectorCRef& d_hat) noexcept {
  const auto start = std::chrono::steady_clock::now();
  mpc::ControlResult& res = result_;
  res.fallback = mpc::Fallback::None;
  const bool sizes = x.size() == 9 && r.rows() == 9 && r.cols() >= 1 && d_hat.size() == 0;
  if (!sizes || !all_finite(x) || !all_finite(r.col(0))) {
    res.status = Status::InvalidInput;
    res.fallback = mpc::Fallback::SteadyInput;
    res.u.setZero();  // hold the commanded acceleration
    return res;
  }
  const PositionPidSettings& s = settings_;
  const Vector3 p = x.segment<3>(0), v = x.segment<3>(3), a = x.segment<3>(6);
  const Vector3 p_ref = r.col(0).segment<3>(0);
  const Vector3 v_ref = r.col(0).segment<3>(3), a_ref = r.col(0).segment<3>(6);
  Vector3 v_sp = s.position_gain.cwiseProduct(p_ref - p);
  if (s.feed_forward) v_sp += v_ref;
  v_sp = v_sp.cwiseMax(-s.velocity_max).cwiseMin(s.velocity_max);
  const Vector3 e_v = v_sp - v;
  const double Ts = s.sample_time;
  const Vector3 de = primed_ ? Vector3((e_v - previous_error_) / Ts) : Vector3::Zero();
  Vector3 a_sp =
      s.velocity_gain.cwiseProduct(e_v) + integral_ + s.velocity_derivative.cwiseProduct(de);
  if (s.feed_forward) a_sp += a_ref;
  Vector3 a_lim = a_sp;
  limit_acceleration(a_lim);
  // Anti-windup (PX4: integrate only while not saturated in that direction), clamped.
  for (int i = 0; i < 3; ++i) {
    const bool saturated = std::abs(a_lim(i) - a_sp(i)) > 1e-9 && (a_sp(i) - a_lim(i)) * e_v(i) > 0;
    if (!saturated) integral_(i) += s.velocity_integral(i) * e_v(i) * Ts;
  }
  integral_ = integral_.cwiseMax(-s.integral_max).cwiseMin(s.integral_max);
  previous_error_ = e_v;
  primed_ = true;
  Vector3 jerk = (a_lim - a) / Ts;
  if (s.jerk_max > 0.0) jerk = jerk.cwiseMax(-s.jerk_max).cwiseMin(s.jerk_max);
  res.u = jerk;
  res.x_s.segment<3>(0) = p_ref;
  res.x_s.segment<6>(3).setZero();
  res.y_s = res.x_s;
  res.x_pred.col(0) = x;
  res.cost = 0.0;
  res.status = Status::Ok;
  res.solve_time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace trackmpc::multicopter
