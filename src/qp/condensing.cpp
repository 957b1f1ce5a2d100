#include "trackmpc/qp/condensing.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "qp/spd_inverse.hpp"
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
  u_offset_.assign(n_stages, 0);
  nz_ = 0;
  for (std::size_t k = 0; k < n_stages; ++k) {
    u_offset_[k] = nz_;
    nz_ += ocp.dims[k].nu;
  }
  gamma_.resize(n_stages);
  cost_to_go_.resize(n_stages);
  for (std::size_t k = 0; k < n_stages; ++k) {
    // u_0..u_{k−1} only (the rest of Γ_k is zero); every block is written by
    // compute_predictions(), so no zero fill.
    gamma_[k].resize(ocp.dims[k].nx, u_offset_[k]);
    cost_to_go_[k] = Matrix::Zero(ocp.dims[k].nx, ocp.dims[k].nx);
  }
  H_.resize(nz_, nz_);  // every entry written by compute_hessian()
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
  xbar_.resize(n_stages);
  adj_.resize(n_stages);
  dx_.resize(n_stages);
  for (std::size_t k = 0; k < n_stages; ++k) {
    xbar_[k] = Vector::Zero(ocp.dims[k].nx);
    adj_[k] = Vector::Zero(ocp.dims[k].nx);
    dx_[k] = Vector::Zero(ocp.dims[k].nx);
  }
  compute_predictions(ocp);
  compute_hessian(ocp);
  compute_rows(ocp);
}

// Prediction matrices (Borrelli et al. 2017, eq. 8.8) by column blocks: the block of u_j in
// Γ_k is zero for k <= j, B_j at k = j + 1 and A_{k-1}·(block in Γ_{k-1}) after, so only the
// nonzero blocks are computed (O(N²·n²·m) instead of the O(N²·n²·m·N) of full-width products).
void Condenser::compute_predictions(const OcpQp& ocp) {
  const std::size_t N = u_offset_.size() - 1;
  for (std::size_t j = 0; j < N; ++j) {
    const Index nu = ocp.dims[j].nu, off = u_offset_[j];
    if (nu == 0) continue;
    gamma_[j + 1].middleCols(off, nu) = ocp.B[j];
    for (std::size_t k = j + 1; k < N; ++k) {
      gamma_[k + 1].middleCols(off, nu).noalias() =
          ocp.A[k].lazyProduct(gamma_[k].middleCols(off, nu));
    }
  }
}

// The condensed Hessian from the cost-to-go matrices of the OCP (the Riccati-like structure
// instead of the dense products Σ_k Γ_kᵀQ_kΓ_k; Frison and Jørgensen, "A fast condensing method
// for solution of linear-quadratic control problems", CDC 2013):
//   W_N = Q_N,   W_k = Q_k + A_kᵀ W_{k+1} A_k   (k = N−1..1),
//   H_ii = R_i + B_iᵀW_{i+1}B_i,   H_ij = (B_iᵀW_{i+1}) X_{i+1}^{(j)} + S_i X_i^{(j)}  (j < i),
// with X_k^{(j)} the block of u_j in Γ_k: Σ_{k>i} X_k^{(i)ᵀ}Q_k X_k^{(j)} =
// B_iᵀW_{i+1}X_{i+1}^{(j)} since X_k^{(i)} = Φ(k, i+1)B_i and X_k^{(j)} = Φ(k, i+1)X_{i+1}^{(j)}
// for k > i. The row block of u_i left of the diagonal is one product with Γ_{i+1}'s and Γ_i's
// leading columns: O(N·n³ + N²·n·m²) multiply-adds instead of the O(N²·n²·m) of one adjoint sweep
// per column block. The lower block triangle is computed and mirrored.
void Condenser::compute_hessian(const OcpQp& ocp) {
  const std::size_t N = u_offset_.size() - 1;
  Matrix& W_end = cost_to_go_[N];
  W_end = ocp.Q[N];
  Matrix AW, M;  // A_kᵀW_{k+1} and B_iᵀW_{i+1} (set-up scratch)
  for (std::size_t k = N; k-- > 1;) {
    AW.noalias() = ocp.A[k].transpose() * cost_to_go_[k + 1];
    cost_to_go_[k] = ocp.Q[k];
    cost_to_go_[k].noalias() += AW * ocp.A[k];
  }
  for (std::size_t i = 0; i < N; ++i) {
    const Index nu = ocp.dims[i].nu, off = u_offset_[i];
    if (nu == 0) continue;
    M.noalias() = ocp.B[i].transpose() * cost_to_go_[i + 1];
    auto Hii = H_.block(off, off, nu, nu);
    Hii = ocp.R[i];
    Hii.noalias() += M * ocp.B[i];
    if (off == 0) continue;
    auto Hrow = H_.block(off, 0, nu, off);
    Hrow.noalias() = M * gamma_[i + 1].leftCols(off);
    Hrow.noalias() += ocp.S[i] * gamma_[i].leftCols(off);
  }
  detail::mirror_lower(H_);
}

// The constraint rows D_kΓ_k (+ E_k on u_k's columns) and the rows of Γ_k of bounded states.
void Condenser::compute_rows(const OcpQp& ocp) {
  const std::size_t n_stages = u_offset_.size();
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index ng = ocp.dims[k].ng, nu = ocp.dims[k].nu;
    if (ng > 0) {
      // Γ_k is zero beyond the columns of u_0..u_{k−1}; u_k's columns hold E_k only.
      const Index prefix = u_offset_[k];
      C_.block(g_row_[k], 0, ng, prefix).noalias() = ocp.D[k] * gamma_[k].leftCols(prefix);
      if (nu > 0) C_.block(g_row_[k], prefix, ng, nu) = ocp.E[k];
    }
    for (std::size_t j = 0; j < x_index_[k].size(); ++j) {
      C_.row(x_row_[k] + static_cast<Index>(j)).head(u_offset_[k]) = gamma_[k].row(x_index_[k][j]);
    }
  }
}

void Condenser::check_same_layout(const OcpQp& ocp, const DenseQp& dense) const {
  const std::size_t n_stages = u_offset_.size();
  bool same = ocp.dims.size() == n_stages && dense.nz() == nz_ && dense.n_ineq() == n_rows_ &&
              dense.n_eq() == 0;
  for (std::size_t k = 0; same && k < n_stages; ++k) {
    const Index nu = (k + 1 < n_stages ? u_offset_[k + 1] : nz_) - u_offset_[k];
    same = ocp.dims[k].nu == nu && ocp.dims[k].nx == gamma_[k].rows() &&
           ocp.dims[k].ng == x_row_[k] - g_row_[k];
  }
  if (!same) {
    throw DimensionError("ocp",
                         "expected the stage dimensions given at set-up (and `dense` from "
                         "make_dense() of this Condenser)");
  }
}

void Condenser::update_weights(const OcpQp& ocp, DenseQp& dense) {
  check_same_layout(ocp, dense);
  ocp.validate();
  compute_hessian(ocp);
  dense.H = H_;
  update(ocp, dense);
}

void Condenser::update_matrices(const OcpQp& ocp, DenseQp& dense) {
  check_same_layout(ocp, dense);
  ocp.validate();
  compute_predictions(ocp);
  compute_hessian(ocp);
  compute_rows(ocp);
  dense.H = H_;
  dense.C = C_;
  update(ocp, dense);
}

void Condenser::make_dense(const OcpQp& ocp, DenseQp& dense) {
  if (ocp.dims.size() != u_offset_.size()) {
    throw DimensionError("ocp", "expected " + std::to_string(u_offset_.size()) +
                                    " stages (as at set-up), got " +
                                    std::to_string(ocp.dims.size()));
  }
  // DenseQp(nz_, 0, n_rows_) with H and C copied in without zero-filling them first (on long
  // horizons that pass over fresh pages was a fifth of the condensing set-up).
  dense.H = H_;
  dense.g = Vector::Zero(nz_);
  dense.A_eq = Matrix::Zero(0, nz_);
  dense.b_eq = Vector::Zero(0);
  dense.C = C_;
  dense.c_lb = Vector::Constant(n_rows_, -kInf);
  dense.c_ub = Vector::Constant(n_rows_, kInf);
  dense.z_lb = Vector::Constant(nz_, -kInf);
  dense.z_ub = Vector::Constant(nz_, kInf);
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
