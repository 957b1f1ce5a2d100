#pragma once
// Private: the controllers' automatic choice between the condensed QP (the hot-started dense
// active set, plain or pre-stabilised condensing) and the sparse OcpQp (qp::RiccatiIpm), made at
// set-up when settings.condensing is Auto and settings.backend is DenseActiveSet (the defaults).
// The rule and the measurements it comes from: docs/qp.md "Automatic choice: condensed or
// sparse", docs/performance.md "Condensed vs sparse: the crossover (issue 17, session 9)".
#include <cstdint>

#include "trackmpc/core/types.hpp"
#include "trackmpc/qp/problem.hpp"

namespace trackmpc::mpc::detail {

/// Auto's conditioning threshold (estimated condition number of a condensed Hessian): plain
/// condensing at or below it, else pre-stabilised, else (pre-stabilised still above it) the
/// sparse path. On the shared benchmark QPs the dense solver's inputs are within 1e-9 of a
/// 1e-12 interior-point solution up to 2.3e7 (quad_hover_N30), 2.5e-6 off at 1.3e11
/// (quad_hover_N100); docs/qp.md "Condensing".
constexpr double kAutoCondition = 1e8;

/// Why Auto chose the sparse path.
enum class AutoReason : std::uint8_t {
  None,          ///< it did not (or the condensing was set explicitly)
  Memory,        ///< the pre-stabilised condensation would take the memory past the bound
  Conditioning,  ///< even the pre-stabilised condensed Hessian is ill conditioned
};
/// "none", "memory", "conditioning".
const char* to_string(AutoReason reason) noexcept;

/// The sizes the rule reads.
struct CondensedSizes {
  Index N = 0;     ///< horizon (stages with inputs)
  Index nz = 0;    ///< condensed variables
  Index rows = 0;  ///< condensed inequality rows (plain condensing)
  Index n_u = 0;   ///< bounded inputs (the extra rows of pre-stabilised condensing)
};

/// The sizes of `ocp` and its plain condensation `dense`.
CondensedSizes condensed_sizes(const qp::OcpQp& ocp, const qp::DenseQp& dense);

/// The memory part: sparse when the plain condensation plus the pre-stabilised one (which
/// Auto would add for an ill-conditioned plain Hessian) exceed kMaxCondensedBytes, by the
/// controllers' estimate condensed_qp_bytes (docs/mpc.md "Sizes").
bool sparse_by_memory(const CondensedSizes& s) noexcept;

}  // namespace trackmpc::mpc::detail
