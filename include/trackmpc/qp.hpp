#pragma once
// qp/: see docs/architecture.md. Each public header of the layer is included here.
#include "trackmpc/qp/problem.hpp"
