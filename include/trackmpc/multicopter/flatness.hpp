#pragma once
// Differential flatness of the multicopter (Mellinger & Kumar, ICRA 2011; theory.md F.2):
// the flat outputs σ = (position, yaw) and their derivatives up to snap / yaw acceleration
// determine thrust, attitude, body rates, angular accelerations and torques algebraically.
#include <Eigen/Geometry>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/multicopter/vehicle.hpp"

namespace trackmpc::multicopter {

/// Flat outputs and their derivatives at one instant (world frame, z up).
struct FlatOutput {
  Vector3 position = Vector3::Zero();      ///< m
  Vector3 velocity = Vector3::Zero();      ///< m/s
  Vector3 acceleration = Vector3::Zero();  ///< m/s²
  Vector3 jerk = Vector3::Zero();          ///< m/s³
  Vector3 snap = Vector3::Zero();          ///< m/s⁴
  double yaw = 0.0;                        ///< ψ, rad
  double yaw_rate = 0.0;                   ///< ψ̇, rad/s
  double yaw_acceleration = 0.0;           ///< ψ̈, rad/s²
};

/// The full state and inputs implied by a FlatOutput.
struct FlatState {
  Status status = Status::NotSetUp;        ///< Ok, Singular (see flat_state) or InvalidInput
  double thrust = 0.0;                     ///< f = ‖r̈ − g‖, mass-normalised, m/s²
  double thrust_newton = 0.0;              ///< m·f, N
  double thrust_rate = 0.0;                ///< ḟ = z_B·j, m/s³
  Matrix3 rotation = Matrix3::Identity();  ///< R = [x_B y_B z_B], body to world
  Eigen::Quaterniond quaternion = Eigen::Quaterniond::Identity();  ///< the same rotation
  Vector3 body_rates = Vector3::Zero();            ///< ω = (p, q, r) in the body frame, rad/s
  Vector3 angular_acceleration = Vector3::Zero();  ///< ω̇ in the body frame, rad/s²
  Vector3 torque = Vector3::Zero();                ///< τ = Jω̇ + ω×Jω, body frame, N m
};

/// Thresholds of the singular configurations.
struct FlatnessSettings {
  double min_thrust = 1e-6;   ///< f below this (free fall) is Singular, m/s²
  double min_heading = 1e-6;  ///< ‖z_B × x_C‖ below this (thrust axis ∥ heading) is Singular
};

/// The flatness map of theory.md F.2. Real-time safe (noexcept, no allocation).
///
///   t = r̈ − g, f = ‖t‖, z_B = t/f; x_C = (cos ψ, sin ψ, 0), y_C = (−sin ψ, cos ψ, 0);
///   y_B = z_B×x_C/‖z_B×x_C‖, x_B = y_B×z_B.
///   ḟ = z_B·j, h_ω = (j − ḟ z_B)/f, p = −h_ω·y_B, q = h_ω·x_B,
///   r = (p (z_B·x_C) + ψ̇ (y_B·y_C)) / (x_B·x_C)   (exact; from d/dt (x_C·y_B) = 0).
///   h_α = [snap − 2ḟ h_ω − f ω_W×(ω_W×z_B)]_⊥ / f, ṗ = −h_α·y_B, q̇ = h_α·x_B,
///   ṙ = (Ṅ − r Ḋ)/D with D = x_B·x_C, N = p (z_B·x_C) + ψ̇ (y_B·y_C) differentiated
///   analytically (ẋ_B = r y_B − q z_B, ẏ_B = −r x_B + p z_B, ż_B = q x_B − p y_B).
///   τ = J ω̇ + ω × J ω.
/// Returns (and stores in out.status) Ok; Singular when f < min_thrust or
/// ‖z_B × x_C‖ < min_heading (out then holds f and, if f > 0, z_B in the rotation's third
/// column, every other field zero or identity: never NaN); InvalidInput for non-finite input.
Status flat_state(const FlatOutput& in, const Vehicle& vehicle, FlatState& out,
                  const FlatnessSettings& settings = {}) noexcept;

/// Mellinger & Kumar's simplified yaw rate r = ψ̇ (z_W·z_B) (not exact for this x_C
/// construction; kept to document and test the difference). Real-time safe.
double simplified_yaw_rate(const FlatOutput& in, const Vehicle& vehicle) noexcept;

}  // namespace trackmpc::multicopter
