#pragma once
// Private helpers shared by the sets/ sources.
#include <string>

#include "trackmpc/sets/lp_solver.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::sets::detail {

/// An LpSolver loaded with P's constraints (objective set per call).
LpSolver make_lp(const Polyhedron& P);
/// Throws NumericalError "<where>: the LP solver failed (status ...)".
[[noreturn]] void throw_lp_error(const std::string& where, LpStatus status);
/// {x_1 <= -1, -x_1 <= -1} in R^dim (for dim 0: {0 <= -1}).
Polyhedron canonical_empty(Index dim);

}  // namespace trackmpc::sets::detail
