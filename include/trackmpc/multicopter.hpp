#pragma once
// multicopter/: see docs/architecture.md. Each public header of the layer is included here.
#include "trackmpc/multicopter/vehicle.hpp"
