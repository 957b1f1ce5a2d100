#include "trackmpc/multicopter/flatness.hpp"

#include <cmath>

namespace trackmpc::multicopter {
namespace {

bool finite_input(const FlatOutput& in) noexcept {
  return in.position.allFinite() && in.velocity.allFinite() && in.acceleration.allFinite() &&
         in.jerk.allFinite() && in.snap.allFinite() && std::isfinite(in.yaw) &&
         std::isfinite(in.yaw_rate) && std::isfinite(in.yaw_acceleration);
}

void reset(FlatState& out) noexcept {
  out.thrust = 0.0;
  out.thrust_newton = 0.0;
  out.thrust_rate = 0.0;
  out.rotation.setIdentity();
  out.quaternion.setIdentity();
  out.body_rates.setZero();
  out.angular_acceleration.setZero();
  out.torque.setZero();
}

}  // namespace

Status flat_state(const FlatOutput& in, const Vehicle& vehicle, FlatState& out,
                  const FlatnessSettings& settings) noexcept {
  reset(out);
  if (!finite_input(in) || !vehicle.gravity.allFinite()) {
    out.status = Status::InvalidInput;
    return out.status;
  }
  // Thrust direction (F.2): t = r̈ − g, f = ‖t‖, z_B = t/f.
  const Vector3 t = in.acceleration - vehicle.gravity;
  const double f = t.norm();
  out.thrust = f;
  out.thrust_newton = vehicle.mass * f;
  if (!(f >= settings.min_thrust) || f == 0.0) {
    out.status = Status::Singular;  // free fall: the attitude is undetermined
    return out.status;
  }
  const Vector3 zb = t / f;
  const double cy = std::cos(in.yaw), sy = std::sin(in.yaw);
  const Vector3 xc(cy, sy, 0.0);
  const Vector3 yc(-sy, cy, 0.0);
  const Vector3 zxc = zb.cross(xc);
  const double nh = zxc.norm();
  if (!(nh >= settings.min_heading) || nh == 0.0) {
    out.rotation.col(2) = zb;  // the thrust axis is known; the heading is not
    out.status = Status::Singular;
    return out.status;
  }
  const Vector3 yb = zxc / nh;
  const Vector3 xb = yb.cross(zb);
  out.rotation.col(0) = xb;
  out.rotation.col(1) = yb;
  out.rotation.col(2) = zb;
  out.quaternion = Eigen::Quaterniond(out.rotation);
  out.quaternion.normalize();

  // Body rates: j = ḟ z_B + f ω_W × z_B.
  const double fdot = zb.dot(in.jerk);
  out.thrust_rate = fdot;
  const Vector3 h_omega = (in.jerk - fdot * zb) / f;
  const double p = -h_omega.dot(yb);
  const double q = h_omega.dot(xb);
  // Exact yaw rate from d/dt(x_C·y_B) = 0 (theory.md F.2); D = x_B·x_C = ‖z_B × x_C‖ > 0.
  const double zb_xc = zb.dot(xc);
  const double yb_yc = yb.dot(yc);
  const double D = xb.dot(xc);
  const double r = (p * zb_xc + in.yaw_rate * yb_yc) / D;
  out.body_rates = Vector3(p, q, r);

  // Angular acceleration: snap = f̈ z_B + 2ḟ ω_W×z_B + f α_W×z_B + f ω_W×(ω_W×z_B).
  const Vector3 omega_w = out.rotation * out.body_rates;
  const Vector3 wz = omega_w.cross(zb);  // = h_ω
  Vector3 v = in.snap - 2.0 * fdot * wz - f * omega_w.cross(wz);
  v -= zb.dot(v) * zb;  // [·]_⊥ removes f̈ z_B
  const Vector3 h_alpha = v / f;
  const double pdot = -h_alpha.dot(yb);
  const double qdot = h_alpha.dot(xb);
  // ṙ from differentiating r D = N, N = p (z_B·x_C) + ψ̇ (y_B·y_C):
  //   Ḋ = −q (z_B·x_C) + ψ̇ (x_B·y_C)
  //   Ṅ = ṗ (z_B·x_C) + p (q D + ψ̇ z_B·y_C) + ψ̈ (y_B·y_C) + ψ̇ (−r x_B·y_C + p z_B·y_C)
  const double psid = in.yaw_rate;
  const double xb_yc = xb.dot(yc);
  const double zb_yc = zb.dot(yc);
  const double Ddot = -q * zb_xc + psid * xb_yc;
  const double Ndot = pdot * zb_xc + p * (q * D + psid * zb_yc) + in.yaw_acceleration * yb_yc +
                      psid * (-r * xb_yc + p * zb_yc);
  const double rdot = (Ndot - r * Ddot) / D;
  out.angular_acceleration = Vector3(pdot, qdot, rdot);

  // Euler's equation in the body frame.
  const Matrix3& J = vehicle.inertia;
  out.torque.noalias() = J * out.angular_acceleration;
  out.torque += out.body_rates.cross(J * out.body_rates);
  out.status = Status::Ok;
  return out.status;
}

double simplified_yaw_rate(const FlatOutput& in, const Vehicle& vehicle) noexcept {
  const Vector3 t = in.acceleration - vehicle.gravity;
  const double f = t.norm();
  if (!(f > 0.0)) return 0.0;
  return in.yaw_rate * (t.z() / f);  // ψ̇ (z_W·z_B)
}

}  // namespace trackmpc::multicopter
