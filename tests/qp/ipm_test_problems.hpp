#pragma once
// Random OcpQps feasible (or infeasible) by construction and a KKT checker that recomputes every
// residual from the OcpQp data and a returned primal-dual solution (used by the RiccatiIpm tests).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "trackmpc/qp/problem.hpp"

namespace trackmpc::qp::ipmtest {

struct Rng {
  explicit Rng(unsigned seed) : gen(seed) {}
  std::mt19937_64 gen;
  double uniform(double lo = -1.0, double hi = 1.0) {
    return std::uniform_real_distribution<double>(lo, hi)(gen);
  }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  Matrix matrix(Index r, Index c) {
    Matrix M(r, c);
    for (Index i = 0; i < r; ++i)
      for (Index j = 0; j < c; ++j) M(i, j) = uniform();
    return M;
  }
  Vector vector(Index n) { return matrix(n, 1); }
};

/// Max KKT violation terms, computed by the test from the data.
struct Kkt {
  double stationarity = 0.0;
  double dynamics = 0.0;
  double bounds = 0.0;           ///< max violation of any bound (x_lb <= x <= x_ub, ...)
  double complementarity = 0.0;  ///< max |ℓ_i| · distance to its active side
  double dual_sign = 0.0;        ///< max wrong-signed multiplier (on a side that is infinite)
  double max() const {
    return std::max({stationarity, dynamics, bounds, complementarity, dual_sign});
  }
  std::string str() const {
    char buf[160];
    std::snprintf(buf, sizeof buf, "stat %.2e dyn %.2e bnd %.2e comp %.2e sign %.2e", stationarity,
                  dynamics, bounds, complementarity, dual_sign);
    return buf;
  }
};

inline void row_check(double c, double lb, double ub, double lam, Kkt& r) {
  r.bounds = std::max({r.bounds, lb - c, c - ub});
  if (lb == ub) return;  // an equality: free multiplier, no complementarity condition
  if (lam > 0.0) {
    if (ub == kInf)
      r.dual_sign = std::max(r.dual_sign, lam);
    else
      r.complementarity = std::max(r.complementarity, lam * std::abs(ub - c));
  } else if (lam < 0.0) {
    if (lb == -kInf)
      r.dual_sign = std::max(r.dual_sign, -lam);
    else
      r.complementarity = std::max(r.complementarity, -lam * std::abs(c - lb));
  }
}

/// KKT residuals of (x, u, π, ℓ) for the OcpQp with L = J + Σ πᵀ(Ax+Bu+b-x⁺) + Σ ℓᵀ c.
inline Kkt kkt(const OcpQp& qp, const OcpQpSolution& s) {
  Kkt r;
  const Index N = qp.horizon();
  r.dynamics = (s.x[0] - qp.x0).lpNorm<Eigen::Infinity>();
  for (Index k = 0; k <= N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const Index nu = qp.dims[kk].nu, nx = qp.dims[kk].nx, ng = qp.dims[kk].ng;
    Vector gx = qp.Q[kk] * s.x[kk] + qp.S[kk].transpose() * s.u[kk] + qp.q[kk] + s.lam_x[kk] +
                qp.D[kk].transpose() * s.lam_g[kk];
    Vector gu = qp.S[kk] * s.x[kk] + qp.R[kk] * s.u[kk] + qp.r[kk] + s.lam_u[kk] +
                qp.E[kk].transpose() * s.lam_g[kk];
    if (k < N) {
      gx += qp.A[kk].transpose() * s.pi[kk];
      gu += qp.B[kk].transpose() * s.pi[kk];
      const Vector d = qp.A[kk] * s.x[kk] + qp.B[kk] * s.u[kk] + qp.b[kk] - s.x[kk + 1];
      if (d.size()) r.dynamics = std::max(r.dynamics, d.lpNorm<Eigen::Infinity>());
    }
    if (k > 0) gx -= s.pi[kk - 1];
    if (k > 0 && nx) r.stationarity = std::max(r.stationarity, gx.lpNorm<Eigen::Infinity>());
    if (nu) r.stationarity = std::max(r.stationarity, gu.lpNorm<Eigen::Infinity>());
    if (k == 0) {
      if (nx) r.dual_sign = std::max(r.dual_sign, s.lam_x[0].lpNorm<Eigen::Infinity>());
    } else {
      for (Index i = 0; i < nx; ++i)
        row_check(s.x[kk](i), qp.x_lb[kk](i), qp.x_ub[kk](i), s.lam_x[kk](i), r);
    }
    for (Index i = 0; i < nu; ++i)
      row_check(s.u[kk](i), qp.u_lb[kk](i), qp.u_ub[kk](i), s.lam_u[kk](i), r);
    const Vector c = qp.D[kk] * s.x[kk] + qp.E[kk] * s.u[kk];
    for (Index i = 0; i < ng; ++i)
      row_check(c(i), qp.g_lb[kk](i), qp.g_ub[kk](i), s.lam_g[kk](i), r);
  }
  return r;
}

inline double objective(const OcpQp& qp, const OcpQpSolution& s) {
  double J = 0.0;
  for (std::size_t k = 0; k < qp.dims.size(); ++k) {
    J += 0.5 * s.x[k].dot(qp.Q[k] * s.x[k]) + s.u[k].dot(qp.S[k] * s.x[k]) +
         0.5 * s.u[k].dot(qp.R[k] * s.u[k]) + qp.q[k].dot(s.x[k]) + qp.r[k].dot(s.u[k]);
  }
  return J;
}

struct RandomOptions {
  int n_min = 1, n_max = 5;
  int m_min = 1, m_max = 3;
  int N_min = 1, N_max = 12;
  int ng_max = 2;
  bool varying_dims = true;
  double p_bound = 0.5;     ///< probability that a bound side is finite
  double p_active = 0.3;    ///< probability that a finite side passes through the feasible point
  double p_equality = 0.1;  ///< probability that a general row is an equality
  double p_singular = 0.2;  ///< probability of a rank-deficient stage Hessian (then boxed)
  double cond = 1.0;        ///< Hessian eigenvalues spread over [1/cond, cond]
};

/// Random OcpQp with a known feasible point (x*, u*): bounds are placed around it.
inline OcpQp random_feasible(Rng& rng, const RandomOptions& o = {}) {
  const int N = rng.integer(o.N_min, o.N_max);
  const int n = rng.integer(o.n_min, o.n_max);
  const int m = rng.integer(o.m_min, o.m_max);
  std::vector<StageDims> dims(static_cast<std::size_t>(N + 1));
  for (int k = 0; k <= N; ++k) {
    StageDims d;
    d.nx = o.varying_dims ? std::max(1, n + rng.integer(-1, 1)) : n;
    d.nu = k == N ? 0 : (o.varying_dims ? std::max(1, m + rng.integer(-1, 1)) : m);
    d.ng = rng.integer(0, o.ng_max);
    dims[static_cast<std::size_t>(k)] = d;
  }
  OcpQp qp(dims);
  std::vector<Vector> x(dims.size()), u(dims.size());
  x[0] = rng.vector(dims[0].nx);
  qp.x0 = x[0];
  for (int k = 0; k <= N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const Index nx = dims[kk].nx, nu = dims[kk].nu, ng = dims[kk].ng;
    u[kk] = rng.vector(nu);
    if (k < N) {
      qp.A[kk] = rng.matrix(dims[kk + 1].nx, nx) * (1.1 / std::sqrt(double(nx)));
      qp.B[kk] = rng.matrix(dims[kk + 1].nx, nu);
      qp.b[kk] = 0.1 * rng.vector(dims[kk + 1].nx);
      x[kk + 1] = qp.A[kk] * x[kk] + qp.B[kk] * u[kk] + qp.b[kk];
    }
    // Stage Hessian V diag(e) Vᵀ, e log-spread over [1/cond, cond], maybe rank deficient.
    const Index nv = nx + nu;
    const bool singular = rng.chance(o.p_singular);
    Eigen::HouseholderQR<Matrix> qr(rng.matrix(nv, nv));
    const Matrix V = qr.householderQ();
    Vector e(nv);
    for (Index i = 0; i < nv; ++i) {
      e(i) = std::pow(o.cond, rng.uniform());
      if (singular && rng.chance(0.5)) e(i) = 0.0;
    }
    Matrix H = V * e.asDiagonal() * V.transpose();
    H = 0.5 * (H + H.transpose()).eval();
    // H in the [x; u] layout of problem.hpp: [Q Sᵀ; S R].
    qp.Q[kk] = H.topLeftCorner(nx, nx);
    qp.S[kk] = H.bottomLeftCorner(nu, nx);
    qp.R[kk] = H.bottomRightCorner(nu, nu);
    qp.q[kk] = rng.vector(nx);
    qp.r[kk] = rng.vector(nu);
    auto place = [&](double v, double& lb, double& ub, bool force) {
      const bool has_l = force || rng.chance(o.p_bound);
      const bool has_u = force || rng.chance(o.p_bound);
      lb = has_l ? v - (rng.chance(o.p_active) ? 0.0 : rng.uniform(0.05, 1.0)) : -kInf;
      ub = has_u ? v + (rng.chance(o.p_active) ? 0.0 : rng.uniform(0.05, 1.0)) : kInf;
      if (lb == ub) ub = lb + 1e-3;  // equalities only where asked for
    };
    if (k > 0)
      for (Index i = 0; i < nx; ++i) place(x[kk](i), qp.x_lb[kk](i), qp.x_ub[kk](i), singular);
    for (Index i = 0; i < nu; ++i) place(u[kk](i), qp.u_lb[kk](i), qp.u_ub[kk](i), singular);
    qp.D[kk] = rng.matrix(ng, nx);
    qp.E[kk] = rng.matrix(ng, nu);
    const Vector c = qp.D[kk] * x[kk] + qp.E[kk] * u[kk];
    for (Index i = 0; i < ng; ++i) {
      if (rng.chance(o.p_equality)) {
        qp.g_lb[kk](i) = qp.g_ub[kk](i) = c(i);
      } else {
        place(c(i), qp.g_lb[kk](i), qp.g_ub[kk](i), false);
      }
    }
  }
  return qp;
}

/// MPC for tracking with the artificial steady state θ = (x_s, u_s) carried as extra inputs of
/// stage 0 and extra states of stages 1..N (theory.md A.4, terminal-equality case):
///   x(N) = x_s,  (A - I) x_s + B u_s = 0  (equalities at stage N),  bounds on x, u, θ.
struct TrackingData {
  Matrix A, B;
  Matrix Q, R, T;
  Vector xmin, xmax, umin, umax;
  double ss_scale = 0.99;
  int N = 3;
};

inline OcpQp tracking_qp(const TrackingData& d, const Vector& x0, const Vector& x_target) {
  const Index n = d.A.rows(), m = d.B.cols(), nt = n + m;
  const int N = d.N;
  std::vector<StageDims> dims(static_cast<std::size_t>(N + 1));
  dims[0] = {n, m + nt, 0};
  for (int k = 1; k < N; ++k) dims[static_cast<std::size_t>(k)] = {n + nt, m, 0};
  dims[static_cast<std::size_t>(N)] = {n + nt, 0, 2 * n};
  OcpQp qp(dims);
  qp.x0 = x0;
  // Selectors: θ = [x_s; u_s].
  const Matrix Mx = (Matrix(n, nt) << Matrix::Identity(n, n), Matrix::Zero(n, m)).finished();
  const Matrix Mu = (Matrix(m, nt) << Matrix::Zero(m, n), Matrix::Identity(m, m)).finished();
  for (int k = 0; k <= N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const Index nx = dims[kk].nx, nu = dims[kk].nu;
    // z = [x; u] of the stage in the OcpQp layout, cost ‖x - x_s‖²_Q + ‖u - u_s‖²_R (×2 for ½).
    Matrix Jx = Matrix::Zero(n, nx + nu), Ju = Matrix::Zero(m, nx + nu);
    if (k == 0) {
      Jx.block(0, 0, n, n).setIdentity();
      Jx.block(0, nx + m, n, nt) = -Mx;
      Ju.block(0, nx, m, m).setIdentity();
      Ju.block(0, nx + m, m, nt) = -Mu;
    } else {
      Jx.block(0, 0, n, n).setIdentity();
      Jx.block(0, n, n, nt) = -Mx;
      if (k < N) {
        Ju.block(0, nx, m, m).setIdentity();
        Ju.block(0, n, m, nt) = -Mu;
      }
    }
    Matrix H = 2.0 * (Jx.transpose() * d.Q * Jx);
    if (k < N) H += 2.0 * (Ju.transpose() * d.R * Ju);
    Vector g = Vector::Zero(nx + nu);
    if (k == N) {
      // Offset cost ‖x_s - x_t‖²_T.
      Matrix Jt = Matrix::Zero(n, nx);
      Jt.block(0, n, n, nt) = Mx;
      H.topLeftCorner(nx, nx) += 2.0 * Jt.transpose() * d.T * Jt;
      g.head(nx) = -2.0 * Jt.transpose() * d.T * x_target;
    }
    qp.Q[kk] = H.topLeftCorner(nx, nx);
    qp.S[kk] = H.bottomLeftCorner(nu, nx);
    qp.R[kk] = H.bottomRightCorner(nu, nu);
    qp.q[kk] = g.head(nx);
    qp.r[kk] = g.tail(nu);
    if (k < N) {
      const std::size_t k1 = kk + 1;
      Matrix& A = qp.A[kk];
      Matrix& B = qp.B[kk];
      A.setZero();
      B.setZero();
      A.topLeftCorner(n, n) = d.A;
      B.topLeftCorner(n, m) = d.B;
      if (k == 0) {
        B.block(n, m, nt, nt).setIdentity();  // θ_1 = θ (an input of stage 0)
      } else {
        A.block(n, n, nt, nt).setIdentity();  // θ_{k+1} = θ_k
      }
      (void)k1;
      qp.u_lb[kk].head(m) = d.umin;
      qp.u_ub[kk].head(m) = d.umax;
      if (k == 0) {
        qp.u_lb[kk].segment(m, n) = d.ss_scale * d.xmin;
        qp.u_ub[kk].segment(m, n) = d.ss_scale * d.xmax;
        qp.u_lb[kk].segment(m + n, m) = d.ss_scale * d.umin;
        qp.u_ub[kk].segment(m + n, m) = d.ss_scale * d.umax;
      }
    }
    if (k > 0) {
      qp.x_lb[kk].head(n) = d.xmin;
      qp.x_ub[kk].head(n) = d.xmax;
    }
    if (k == N) {
      // x_N - x_s = 0 and (A - I) x_s + B u_s = 0.
      qp.D[kk].setZero();
      qp.D[kk].block(0, 0, n, n).setIdentity();
      qp.D[kk].block(0, n, n, n) = -Matrix::Identity(n, n);
      qp.D[kk].block(n, n, n, n) = d.A - Matrix::Identity(n, n);
      qp.D[kk].block(n, 2 * n, n, m) = d.B;
      qp.g_lb[kk].setZero();
      qp.g_ub[kk].setZero();
    }
  }
  return qp;
}

}  // namespace trackmpc::qp::ipmtest
