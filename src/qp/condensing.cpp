#include "trackmpc/qp/condensing.hpp"

#include <cmath>
#include <string>

#include "trackmpc/core/error.hpp"

namespace trackmpc::qp {

Condenser::Condenser(const OcpQp& ocp) {
  setup(ocp);
}

Condenser::Condenser(const OcpQp& ocp, DenseQp& dense) {
  setup(ocp);
  make_dense(ocp, dense);
}

void Condenser::setup(const OcpQp& ocp) {
  ocp.validate();
  const std::size_t n_stages = ocp.dims.size();
  const std::size_t N = n_stages - 1;
  u_offset_.assign(n_stages, 0);
  nz_ = 0;
  for (std::size_t k = 0; k < n_stages; ++k) {
    u_offset_[k] = nz_;
    nz_ += ocp.dims[k].nu;
  }
  // Prediction matrices (Borrelli et al. 2017, eq. 8.8): Γ_0 = 0,
  // Γ_{k+1} = A_k Γ_k + B_k E_k, with E_k the selector of u_k in z.
  gamma_.resize(n_stages);
  gamma_[0] = Matrix::Zero(ocp.dims[0].nx, nz_);
  for (std::size_t k = 0; k < N; ++k) {
    gamma_[k + 1] = ocp.A[k] * gamma_[k];
    gamma_[k + 1].middleCols(u_offset_[k], ocp.dims[k].nu) += ocp.B[k];
  }
  // Condensed Hessian: Σ_k Γ_kᵀQ_kΓ_k + E_kᵀS_kΓ_k + Γ_kᵀS_kᵀE_k + E_kᵀR_kE_k.
  H_ = Matrix::Zero(nz_, nz_);
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index nu = ocp.dims[k].nu, off = u_offset_[k];
    H_.noalias() += gamma_[k].transpose() * (ocp.Q[k] * gamma_[k]);
    if (nu > 0) {
      const Matrix SG = ocp.S[k] * gamma_[k];
      H_.middleRows(off, nu) += SG;
      H_.middleCols(off, nu) += SG.transpose();
      H_.block(off, off, nu, nu) += ocp.R[k];
    }
  }
  H_ = 0.5 * (H_ + H_.transpose()).eval();

  // Constraint rows: per stage, general constraints, then bounded state components (k >= 1;
  // the stage-0 state is x0, so its bounds are not constraints).
  g_row_.assign(n_stages, 0);
  x_row_.assign(n_stages, 0);
  x_index_.assign(n_stages, {});
  n_rows_ = 0;
  for (std::size_t k = 0; k < n_stages; ++k) {
    g_row_[k] = n_rows_;
    n_rows_ += ocp.dims[k].ng;
    x_row_[k] = n_rows_;
    if (k == 0) continue;
    for (Index i = 0; i < ocp.dims[k].nx; ++i) {
      if (std::isfinite(ocp.x_lb[k](i)) || std::isfinite(ocp.x_ub[k](i))) {
        x_index_[k].push_back(i);
      }
    }
    n_rows_ += static_cast<Index>(x_index_[k].size());
  }
  C_ = Matrix::Zero(n_rows_, nz_);
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index ng = ocp.dims[k].ng, nu = ocp.dims[k].nu;
    if (ng > 0) {
      C_.middleRows(g_row_[k], ng).noalias() = ocp.D[k] * gamma_[k];
      if (nu > 0) C_.block(g_row_[k], u_offset_[k], ng, nu) += ocp.E[k];
    }
    for (std::size_t j = 0; j < x_index_[k].size(); ++j) {
      C_.row(x_row_[k] + static_cast<Index>(j)) = gamma_[k].row(x_index_[k][j]);
    }
  }

  xbar_.resize(n_stages);
  adj_.resize(n_stages);
  dx_.resize(n_stages);
  for (std::size_t k = 0; k < n_stages; ++k) {
    xbar_[k] = Vector::Zero(ocp.dims[k].nx);
    adj_[k] = Vector::Zero(ocp.dims[k].nx);
    dx_[k] = Vector::Zero(ocp.dims[k].nx);
  }
}

void Condenser::make_dense(const OcpQp& ocp, DenseQp& dense) {
  if (ocp.dims.size() != u_offset_.size()) {
    throw DimensionError("ocp", "expected " + std::to_string(u_offset_.size()) +
                                    " stages (as at set-up), got " +
                                    std::to_string(ocp.dims.size()));
  }
  dense = DenseQp(nz_, 0, n_rows_);
  dense.H = H_;
  dense.C = C_;
  update(ocp, dense);
}

void Condenser::update(const OcpQp& ocp, DenseQp& dense) noexcept {
  const std::size_t n_stages = u_offset_.size();
  if (n_stages == 0) return;
  const std::size_t N = n_stages - 1;
  // Free response x̄_{k+1} = A_k x̄_k + b_k.
  xbar_[0] = ocp.x0;
  for (std::size_t k = 0; k < N; ++k) {
    xbar_[k + 1].noalias() = ocp.A[k] * xbar_[k];
    xbar_[k + 1] += ocp.b[k];
  }
  // Gradient g = ∂J/∂z at z = 0 by the adjoint recursion (avoids forming Γ_kᵀ(...)):
  //   p_N = Q_N x̄_N + q_N,  g_k = S_k x̄_k + r_k + B_kᵀp_{k+1},  p_k = Q_k x̄_k + q_k + A_kᵀp_{k+1}.
  adj_[N].noalias() = ocp.Q[N] * xbar_[N];
  adj_[N] += ocp.q[N];
  for (std::size_t k = N; k-- > 0;) {
    const Index nu = ocp.dims[k].nu;
    auto gk = dense.g.segment(u_offset_[k], nu);
    gk.noalias() = ocp.S[k] * xbar_[k];
    gk += ocp.r[k];
    gk.noalias() += ocp.B[k].transpose() * adj_[k + 1];
    adj_[k].noalias() = ocp.Q[k] * xbar_[k];
    adj_[k] += ocp.q[k];
    adj_[k].noalias() += ocp.A[k].transpose() * adj_[k + 1];
  }
  // Bounds.
  for (std::size_t k = 0; k < N; ++k) {
    const Index nu = ocp.dims[k].nu;
    dense.z_lb.segment(u_offset_[k], nu) = ocp.u_lb[k];
    dense.z_ub.segment(u_offset_[k], nu) = ocp.u_ub[k];
  }
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index ng = ocp.dims[k].ng;
    for (Index i = 0; i < ng; ++i) {
      const double shift = ocp.D[k].row(i).dot(xbar_[k]);
      dense.c_lb(g_row_[k] + i) = ocp.g_lb[k](i) - shift;
      dense.c_ub(g_row_[k] + i) = ocp.g_ub[k](i) - shift;
    }
    const auto& idx = x_index_[k];
    for (std::size_t j = 0; j < idx.size(); ++j) {
      const Index row = x_row_[k] + static_cast<Index>(j);
      dense.c_lb(row) = ocp.x_lb[k](idx[j]) - xbar_[k](idx[j]);
      dense.c_ub(row) = ocp.x_ub[k](idx[j]) - xbar_[k](idx[j]);
    }
  }
}

void Condenser::expand(const OcpQp& ocp, const DenseQpSolution& s, OcpQpSolution& out) noexcept {
  const std::size_t n_stages = u_offset_.size();
  if (n_stages == 0) return;
  const std::size_t N = n_stages - 1;
  out.x[0] = ocp.x0;
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index nu = ocp.dims[k].nu, ng = ocp.dims[k].ng;
    out.u[k] = s.z.segment(u_offset_[k], nu);
    out.lam_u[k] = s.lam_z.segment(u_offset_[k], nu);
    out.lam_g[k] = s.lam_c.segment(g_row_[k], ng);
    out.lam_x[k].setZero();
    const auto& idx = x_index_[k];
    for (std::size_t j = 0; j < idx.size(); ++j) {
      out.lam_x[k](idx[j]) = s.lam_c(x_row_[k] + static_cast<Index>(j));
    }
    if (k < N) {
      out.x[k + 1].noalias() = ocp.A[k] * out.x[k];
      out.x[k + 1].noalias() += ocp.B[k] * out.u[k];
      out.x[k + 1] += ocp.b[k];
    }
  }
  // Stationarity of L in x_k (k >= 1) gives the dynamics multipliers backwards:
  //   pi_{k-1} = Q_k x_k + S_kᵀu_k + q_k + A_kᵀpi_k + lam_x_k + D_kᵀlam_g_k   (pi_N := 0).
  for (std::size_t k = N; k >= 1; --k) {
    Vector& p = out.pi[k - 1];
    p.noalias() = ocp.Q[k] * out.x[k];
    p.noalias() += ocp.S[k].transpose() * out.u[k];
    p += ocp.q[k];
    p += out.lam_x[k];
    p.noalias() += ocp.D[k].transpose() * out.lam_g[k];
    if (k < N) p.noalias() += ocp.A[k].transpose() * out.pi[k];
  }
}

}  // namespace trackmpc::qp
