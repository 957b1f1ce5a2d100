#pragma once
// sets/: see docs/architecture.md. Each public header of the layer is included here.
#include "trackmpc/sets/invariant.hpp"
#include "trackmpc/sets/lp_solver.hpp"
#include "trackmpc/sets/polyhedron.hpp"
