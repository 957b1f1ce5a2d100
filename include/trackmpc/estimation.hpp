#pragma once
// estimation/: see docs/architecture.md. Each public header of the layer is included here.
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/estimation/offset_free_estimator.hpp"
