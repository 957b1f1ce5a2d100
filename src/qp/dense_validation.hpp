#pragma once
// The dense active-set solver's validation (internal): DenseQp::validate_except_definiteness()
// with H's symmetry test left to the caller (the constructor), which reads both triangles of H
// anyway (the solver's symmetrisation, symmetrise() in dense_solver.cpp) and must then reject an
// asymmetric H with check_symmetric()'s named error.
#include "trackmpc/qp/problem.hpp"

namespace trackmpc::qp::detail {

/// Throws what DenseQp::validate_except_definiteness() throws, except for an asymmetric H
/// (checked only if something else fails, as that function's first check).
void validate_except_definiteness_and_symmetry(const DenseQp& qp);

/// True if H is nz x nz, finite and symmetric (check_symmetric()'s test), A_eq n_eq x nz and C
/// n_ineq x nz, both finite: every check of the solver's update_matrices() passes, without
/// building the argument names (on di_track_N10 check_finite() and check_symmetric() were 17 %
/// of an update).
bool matrices_plainly_valid(const DenseQp& qp, Index nz, Index n_eq, Index n_ineq);

}  // namespace trackmpc::qp::detail
