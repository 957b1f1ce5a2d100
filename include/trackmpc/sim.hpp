#pragma once
// sim/: see docs/architecture.md. Each public header of the layer is included here.
#include "trackmpc/sim/closed_loop.hpp"
#include "trackmpc/sim/multicopter_plant.hpp"
#include "trackmpc/sim/plant.hpp"
#include "trackmpc/sim/trace.hpp"
