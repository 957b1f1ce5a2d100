#pragma once
// Private: exact 2-D linear images of polyhedra for the feasible-set figures.
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc::detail {

/// The polygon {(v_i, v_j) : v ∈ P}: support points in 8 directions, then every edge's outer
/// normal is tested and the support point inserted until every edge is a facet. Each LP is
/// solved from scratch (one-shot LpSolver::solve); with warm starts the sets layer's
/// project_2d() returned non-optimal support points on polyhedra with equality rows (a thin
/// rectangle lost a vertex), see docs/mpc.md. Throws InfeasibleError when P is empty.
sets::Polygon project_2d(const sets::Polyhedron& P, Index i, Index j);

}  // namespace trackmpc::mpc::detail
