#pragma once
// multicopter/: see docs/architecture.md. Each public header of the layer is included here.
#include "trackmpc/multicopter/collision.hpp"
#include "trackmpc/multicopter/feasibility.hpp"
#include "trackmpc/multicopter/flat_trajectory.hpp"
#include "trackmpc/multicopter/flatness.hpp"
#include "trackmpc/multicopter/jerk_limited.hpp"
#include "trackmpc/multicopter/motion_primitive.hpp"
#include "trackmpc/multicopter/piecewise_polynomial.hpp"
#include "trackmpc/multicopter/polynomial_collision.hpp"
#include "trackmpc/multicopter/replanner.hpp"
#include "trackmpc/multicopter/time_allocation.hpp"
#include "trackmpc/multicopter/vehicle.hpp"
#include "trackmpc/multicopter/waypoints.hpp"
