#pragma once
// Vehicle parameters shared by every multicopter algorithm.
#include "trackmpc/core/types.hpp"

namespace trackmpc::multicopter {

/// A multicopter: rigid body with a thrust along its body z axis and body-rate (or torque)
/// control. Thrusts are mass-normalised (m/s²).
struct Vehicle {
  double mass = 1.0;                             ///< kg
  Matrix3 inertia = Matrix3::Identity() * 0.01;  ///< kg m², body frame
  double f_min = 5.0;                            ///< minimum mass-normalised thrust, m/s²
  double f_max = 30.0;                           ///< maximum mass-normalised thrust, m/s²
  double omega_max = 20.0;                       ///< body-rate limit on |(ω_x, ω_y)|, rad/s
  Vector3 gravity = Vector3(0.0, 0.0, -9.81);    ///< m/s², world frame
  double v_max = 0.0;                            ///< optional speed limit, m/s; 0 = none

  /// Set-up check: mass > 0, inertia SPD, 0 <= f_min < f_max, omega_max > 0, finite gravity,
  /// v_max >= 0. Throws InvalidArgument naming the field.
  void validate() const;
};

}  // namespace trackmpc::multicopter
