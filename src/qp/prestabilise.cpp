// Pre-stabilised condensing: the transformation u_k = K_k x_k + v_k of an OcpQp (condensing.hpp).
#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <string>

#include "trackmpc/core/error.hpp"
#include "trackmpc/qp/condensing.hpp"

namespace trackmpc::qp {
namespace {

// A Riccati pivot Λ_k with a Cholesky pivot below this fraction of max |Λ_ii| is singular.
constexpr double kMinPivot = 1e-14;

bool finite_bound(const OcpQp& ocp, std::size_t k, Index i) {
  return std::isfinite(ocp.u_lb[k](i)) || std::isfinite(ocp.u_ub[k](i));
}

}  // namespace

Prestabiliser::Prestabiliser(const OcpQp& ocp, OcpQp& out) {
  ocp.validate();
  const std::size_t n_stages = ocp.dims.size(), N = n_stages - 1;
  K_.assign(N, Matrix());
  bounded_.assign(n_stages, {});
  // The unconstrained Riccati recursion of the OcpQp's own cost (see the header).
  Matrix P = ocp.Q[N];
  for (std::size_t k = N; k-- > 0;) {
    const Matrix PB = P * ocp.B[k];
    Matrix Lambda = ocp.R[k] + ocp.B[k].transpose() * PB;
    Lambda = 0.5 * (Lambda + Lambda.transpose()).eval();
    const Matrix M = ocp.S[k] + PB.transpose() * ocp.A[k];  // nu x nx
    const Eigen::LLT<Matrix> llt(Lambda);
    const double lmax = Lambda.size() ? Lambda.diagonal().cwiseAbs().maxCoeff() : 0.0;
    if (Lambda.size() &&
        (llt.info() != Eigen::Success ||
         !(llt.matrixLLT().diagonal().array().square().minCoeff() > kMinPivot * lmax))) {
      throw InvalidArgument("ocp",
                            "pre-stabilised condensing needs positive definite Riccati "
                            "pivots R_k + B_kᵀP_{k+1}B_k, but stage " +
                                std::to_string(k) + "'s is singular");
    }
    K_[k] = Lambda.size() ? Matrix(-llt.solve(M)) : Matrix::Zero(0, ocp.dims[k].nx);
    P = ocp.Q[k] + ocp.A[k].transpose() * P * ocp.A[k] + M.transpose() * K_[k];
    P = 0.5 * (P + P.transpose()).eval();
  }
  // The transformed QP's dimensions: stage k's general rows, then one per bounded input.
  std::vector<StageDims> dims = ocp.dims;
  for (std::size_t k = 0; k < N; ++k) {
    for (Index i = 0; i < ocp.dims[k].nu; ++i) {
      if (finite_bound(ocp, k, i)) bounded_[k].push_back(i);
    }
    dims[k].ng += static_cast<Index>(bounded_[k].size());
  }
  out = OcpQp(dims);
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index ng = ocp.dims[k].ng;
    out.Q[k] = ocp.Q[k];
    out.R[k] = ocp.R[k];
    out.S[k] = ocp.S[k];
    out.D[k].topRows(ng) = ocp.D[k];
    out.E[k].topRows(ng) = ocp.E[k];
    if (k == N) continue;
    const Matrix& K = K_[k];
    out.A[k] = ocp.A[k] + ocp.B[k] * K;
    out.B[k] = ocp.B[k];
    const Matrix SK = ocp.S[k].transpose() * K;  // nx x nx
    out.Q[k] += SK + SK.transpose() + K.transpose() * ocp.R[k] * K;
    out.Q[k] = 0.5 * (out.Q[k] + out.Q[k].transpose()).eval();
    out.S[k] += ocp.R[k] * K;
    if (ng > 0) out.D[k].topRows(ng) += ocp.E[k] * K;
    for (std::size_t j = 0; j < bounded_[k].size(); ++j) {
      const Index row = ng + static_cast<Index>(j), i = bounded_[k][j];
      out.D[k].row(row) = K.row(i);
      out.E[k](row, i) = 1.0;
    }
  }
  x_.resize(n_stages);
  for (std::size_t k = 0; k < n_stages; ++k) x_[k] = Vector::Zero(ocp.dims[k].nx);
  update(ocp, out);
}

void Prestabiliser::update(const OcpQp& ocp, OcpQp& out) const noexcept {
  const std::size_t n_stages = K_.size() + 1, N = K_.size();
  if (ocp.dims.size() != n_stages || out.dims.size() != n_stages) return;
  out.x0 = ocp.x0;
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index ng = ocp.dims[k].ng;
    out.q[k] = ocp.q[k];
    if (k < N) out.q[k].noalias() += K_[k].transpose() * ocp.r[k];
    out.r[k] = ocp.r[k];
    out.x_lb[k] = ocp.x_lb[k];
    out.x_ub[k] = ocp.x_ub[k];
    out.g_lb[k].head(ng) = ocp.g_lb[k];
    out.g_ub[k].head(ng) = ocp.g_ub[k];
    for (std::size_t j = 0; j < bounded_[k].size(); ++j) {
      const Index row = ng + static_cast<Index>(j), i = bounded_[k][j];
      out.g_lb[k](row) = ocp.u_lb[k](i);
      out.g_ub[k](row) = ocp.u_ub[k](i);
    }
    if (k < N) out.b[k] = ocp.b[k];
  }
}

void Prestabiliser::recover(const OcpQp& ocp, const Condenser& layout, const VectorCRef& v,
                            VectorRef u) const noexcept {
  const std::size_t N = K_.size();
  if (ocp.dims.size() != N + 1 || u.size() != v.size()) return;
  x_[0] = ocp.x0;
  for (std::size_t k = 0; k < N; ++k) {
    const Index off = layout.input_offset(static_cast<Index>(k)), nu = ocp.dims[k].nu;
    auto uk = u.segment(off, nu);
    uk = v.segment(off, nu);
    uk.noalias() += K_[k] * x_[k];
    x_[k + 1].noalias() = ocp.A[k] * x_[k];
    x_[k + 1].noalias() += ocp.B[k] * uk;
    x_[k + 1] += ocp.b[k];
  }
}

double condition_estimate(const Matrix& H, int iterations) {
  const Index n = H.rows();
  if (n == 0) return 1.0;
  const Eigen::LLT<Matrix> llt(H);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  // A start with every eigencomponent present (a fixed, non-symmetric pattern).
  Vector start(n);
  for (Index i = 0; i < n; ++i) start(i) = 1.0 + 0.37 * static_cast<double>(i % 7);
  start.normalize();
  Vector v = start, w(n);
  double lmax = 0.0, mu = 0.0;
  for (int it = 0; it < iterations; ++it) {
    w.noalias() = H * v;
    lmax = v.dot(w);
    v = w.normalized();
    w = llt.solve(start);
    mu = start.dot(w);
    start = w.normalized();
  }
  if (!(mu > 0.0)) return std::numeric_limits<double>::infinity();
  return lmax * mu;  // λ_max · (1/λ_min)
}

}  // namespace trackmpc::qp
