#include "trackmpc/multicopter/vehicle.hpp"

#include <cmath>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::multicopter {

void Vehicle::validate() const {
  check_positive(mass, "Vehicle.mass");
  check_positive_definite(inertia, "Vehicle.inertia");
  if (!std::isfinite(f_min) || f_min < 0.0) {
    throw InvalidArgument("Vehicle.f_min",
                          "expected a finite value >= 0, got " + std::to_string(f_min));
  }
  if (!std::isfinite(f_max) || !(f_max > f_min)) {
    throw InvalidArgument("Vehicle.f_max",
                          "expected a finite value > f_min = " + std::to_string(f_min) + ", got " +
                              std::to_string(f_max));
  }
  check_positive(omega_max, "Vehicle.omega_max");
  check_finite(gravity, "Vehicle.gravity");
  if (!std::isfinite(v_max) || v_max < 0.0) {
    throw InvalidArgument("Vehicle.v_max", "expected a finite value >= 0 (0 = no limit), got " +
                                               std::to_string(v_max));
  }
}

}  // namespace trackmpc::multicopter
