#pragma once
// model/: see docs/architecture.md. Each public header of the layer is included here.
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/model/riccati.hpp"
#include "trackmpc/model/structure.hpp"
