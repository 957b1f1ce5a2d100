#pragma once
// multicopter/: see docs/architecture.md. Each public header of the layer is included here.
#include "trackmpc/multicopter/flatness.hpp"
#include "trackmpc/multicopter/piecewise_polynomial.hpp"
#include "trackmpc/multicopter/vehicle.hpp"
#include "trackmpc/multicopter/waypoints.hpp"
