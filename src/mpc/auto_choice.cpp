#include "mpc/auto_choice.hpp"

#include <algorithm>

#include "mpc/common.hpp"

namespace trackmpc::mpc::detail {

const char* to_string(AutoReason reason) noexcept {
  switch (reason) {
    case AutoReason::None: return "none";
    case AutoReason::Memory: return "memory";
    case AutoReason::Conditioning: return "conditioning";
  }
  return "none";
}

CondensedSizes condensed_sizes(const qp::OcpQp& ocp, const qp::DenseQp& dense) {
  CondensedSizes s;
  s.N = ocp.horizon();
  s.nz = dense.nz();
  s.rows = dense.n_ineq();
  for (std::size_t k = 0; k < ocp.dims.size(); ++k) {
    const auto& d = ocp.dims[k];
    for (Index i = 0; i < d.nu; ++i) {
      if (ocp.u_lb[k](i) > -qp::kInf || ocp.u_ub[k](i) < qp::kInf) ++s.n_u;
    }
  }
  return s;
}

bool sparse_by_memory(const CondensedSizes& s) noexcept {
  const double nz = static_cast<double>(s.nz), rows = static_cast<double>(s.rows);
  const double both =
      condensed_qp_bytes(nz, rows) + condensed_qp_bytes(nz, rows + static_cast<double>(s.n_u));
  return both > kMaxCondensedBytes;
}

}  // namespace trackmpc::mpc::detail
