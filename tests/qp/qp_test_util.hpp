#pragma once
// Test helpers for the qp layer: KKT residuals recomputed independently of the solvers, random
// problems feasible or infeasible by construction.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/QR>

#include "trackmpc/qp/problem.hpp"

namespace trackmpc::qp::test {

/// KKT residuals of a DenseQp solution, recomputed from the problem data. All relative to the
/// size of the terms they combine (1 + max magnitude), so 1e-8 means 8 digits.
struct Kkt {
  double stationarity = 0.0;     // ‖Hz + g + A_eqᵀy + Cᵀλ_c + λ_z‖∞ / (1 + scale)
  double primal = 0.0;           // max bound violation / (1 + scale of the bounds)
  double dual_sign = 0.0;        // largest multiplier of the wrong sign or at an infinite bound
  double complementarity = 0.0;  // max |λ_i| · distance to the bound it belongs to
  double worst() const {
    return std::max(std::max(stationarity, primal), std::max(dual_sign, complementarity));
  }
};

inline Kkt kkt_residuals(const DenseQp& qp, const DenseQpSolution& s) {
  Kkt k;
  const Vector hz = qp.H * s.z;
  const Vector aty = qp.A_eq.transpose() * s.y_eq;
  const Vector cty = qp.C.transpose() * s.lam_c;
  const Vector r = hz + qp.g + aty + cty + s.lam_z;
  const double scale = std::max({hz.lpNorm<Eigen::Infinity>(), qp.g.lpNorm<Eigen::Infinity>(),
                                 aty.size() ? aty.lpNorm<Eigen::Infinity>() : 0.0,
                                 cty.size() ? cty.lpNorm<Eigen::Infinity>() : 0.0,
                                 s.lam_z.size() ? s.lam_z.lpNorm<Eigen::Infinity>() : 0.0});
  k.stationarity = r.lpNorm<Eigen::Infinity>() / (1.0 + scale);
  auto rows = [&](const Vector& v, const Vector& lb, const Vector& ub, const Vector& lam) {
    for (Index i = 0; i < v.size(); ++i) {
      const double bscale = 1.0 + std::max(std::isfinite(lb(i)) ? std::abs(lb(i)) : 0.0,
                                           std::isfinite(ub(i)) ? std::abs(ub(i)) : 0.0);
      k.primal = std::max(k.primal, std::max(lb(i) - v(i), v(i) - ub(i)) / bscale);
      const double l = lam(i);
      if (l > 0) {
        if (!std::isfinite(ub(i)))
          k.dual_sign = std::max(k.dual_sign, l);
        else
          k.complementarity = std::max(k.complementarity, l * std::abs(ub(i) - v(i)) / bscale);
      } else if (l < 0) {
        if (!std::isfinite(lb(i)))
          k.dual_sign = std::max(k.dual_sign, -l);
        else
          k.complementarity = std::max(k.complementarity, -l * std::abs(v(i) - lb(i)) / bscale);
      }
    }
  };
  const Vector az = qp.A_eq * s.z;
  for (Index i = 0; i < az.size(); ++i) {
    k.primal = std::max(k.primal, std::abs(az(i) - qp.b_eq(i)) / (1.0 + std::abs(qp.b_eq(i))));
  }
  rows(qp.C * s.z, qp.c_lb, qp.c_ub, s.lam_c);
  rows(s.z, qp.z_lb, qp.z_ub, s.lam_z);
  return k;
}

/// Checks a Farkas certificate y of primal infeasibility: returns the relative norm of
/// A_eqᵀy_eq + Cᵀλ_c + λ_z (should be ~0) in `ray_residual` and the support value
/// Σ y_i⁺ub_i − y_i⁻lb_i (should be < 0; +inf if y uses an infinite bound).
inline void farkas_check(const DenseQp& qp, const DenseQpSolution& y, double& ray_residual,
                         double& support) {
  const Vector a = qp.A_eq.transpose() * y.y_eq + qp.C.transpose() * y.lam_c + y.lam_z;
  double scale = 0.0;
  for (Index i = 0; i < y.y_eq.size(); ++i) scale += std::abs(y.y_eq(i)) * qp.A_eq.row(i).norm();
  for (Index i = 0; i < y.lam_c.size(); ++i) scale += std::abs(y.lam_c(i)) * qp.C.row(i).norm();
  scale += y.lam_z.lpNorm<1>();
  ray_residual = a.lpNorm<Eigen::Infinity>() / std::max(scale, 1e-300);
  support = 0.0;
  auto add = [&](double l, double lo, double hi) {
    if (l > 0) support += std::isfinite(hi) ? l * hi : kInf;
    if (l < 0) support += std::isfinite(lo) ? l * lo : kInf;
  };
  for (Index i = 0; i < y.y_eq.size(); ++i) add(y.y_eq(i), qp.b_eq(i), qp.b_eq(i));
  for (Index i = 0; i < y.lam_c.size(); ++i) add(y.lam_c(i), qp.c_lb(i), qp.c_ub(i));
  for (Index i = 0; i < y.lam_z.size(); ++i) add(y.lam_z(i), qp.z_lb(i), qp.z_ub(i));
}

struct Rng {
  explicit Rng(unsigned seed) : gen(seed) {}
  double uniform(double lo = -1.0, double hi = 1.0) {
    return std::uniform_real_distribution<double>(lo, hi)(gen);
  }
  double normal() { return std::normal_distribution<double>(0.0, 1.0)(gen); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen); }
  Matrix matrix(Index r, Index c) {
    Matrix M(r, c);
    for (Index j = 0; j < c; ++j)
      for (Index i = 0; i < r; ++i) M(i, j) = normal();
    return M;
  }
  Vector vector(Index n) { return matrix(n, 1); }
  std::mt19937 gen;
};

/// SPD matrix with condition number `cond` (eigenvalues log-spaced in [1/cond, 1], times scale).
inline Matrix random_spd(Rng& rng, Index n, double cond, double scale = 1.0) {
  Eigen::HouseholderQR<Matrix> qr(rng.matrix(n, n));
  const Matrix Q = qr.householderQ();
  Vector ev(n);
  for (Index i = 0; i < n; ++i) {
    ev(i) = n == 1 ? 1.0 : std::pow(cond, -static_cast<double>(i) / static_cast<double>(n - 1));
  }
  Matrix H = scale * Q * ev.asDiagonal() * Q.transpose();
  return 0.5 * (H + H.transpose());
}

/// Random strictly convex QP with a known primal-dual solution (z*, y*): the active set and the
/// multipliers are chosen first, then g and the bounds are set so that the KKT conditions hold.
/// `degenerate` adds active constraints with zero multipliers.
struct KnownQp {
  DenseQp qp;
  Vector z_star;
};

inline KnownQp random_known_qp(Rng& rng, Index n, Index m_eq, Index m_c, double cond,
                               bool degenerate) {
  KnownQp out;
  DenseQp& qp = out.qp;
  qp = DenseQp(n, m_eq, m_c);
  qp.H = random_spd(rng, n, cond, std::pow(10.0, rng.uniform(-1, 2)));
  qp.A_eq = rng.matrix(m_eq, n);
  qp.C = rng.matrix(m_c, n);
  const Vector z = rng.vector(n);
  out.z_star = z;
  Vector y_eq = rng.vector(m_eq), lam_c = Vector::Zero(m_c), lam_z = Vector::Zero(n);
  Index budget = n - m_eq;  // keep the active rows linearly independent (generic data)
  const Vector cz = qp.C * z;
  qp.b_eq = qp.A_eq * z;
  auto set_row = [&](double v, double& lb, double& ub, double& lam) {
    const int kind = rng.integer(0, 9);
    const bool can_activate = budget > 0;
    if (can_activate && kind <= 2) {  // active upper (or degenerate with y = 0)
      --budget;
      ub = v;
      lb = rng.integer(0, 2) == 0 ? -kInf : v - rng.uniform(0.1, 3.0);
      lam = (degenerate && rng.integer(0, 2) == 0) ? 0.0 : rng.uniform(0.1, 3.0);
    } else if (can_activate && kind <= 5) {  // active lower
      --budget;
      lb = v;
      ub = rng.integer(0, 2) == 0 ? kInf : v + rng.uniform(0.1, 3.0);
      lam = (degenerate && rng.integer(0, 2) == 0) ? 0.0 : -rng.uniform(0.1, 3.0);
    } else if (kind <= 8) {  // inactive with a margin
      lb = rng.integer(0, 3) == 0 ? -kInf : v - rng.uniform(0.05, 2.0);
      ub = rng.integer(0, 3) == 0 ? kInf : v + rng.uniform(0.05, 2.0);
      lam = 0.0;
    } else {  // unbounded row
      lb = -kInf;
      ub = kInf;
      lam = 0.0;
    }
  };
  for (Index i = 0; i < m_c; ++i) set_row(cz(i), qp.c_lb(i), qp.c_ub(i), lam_c(i));
  for (Index i = 0; i < n; ++i) set_row(z(i), qp.z_lb(i), qp.z_ub(i), lam_z(i));
  qp.g = -(qp.H * z + qp.A_eq.transpose() * y_eq + qp.C.transpose() * lam_c + lam_z);
  return out;
}

/// Random QP that is infeasible by construction: rows r_1..r_k (some of them variable bounds)
/// with r_iᵀz <= u_i and a positive combination Σα_i r_i bounded below by Σα_i u_i + gap.
inline DenseQp random_infeasible_qp(Rng& rng, Index n, Index m_eq, Index m_extra) {
  const Index k = std::min<Index>(n, rng.integer(1, 4));
  const Index m_c = k + 1 + m_extra;
  DenseQp qp(n, m_eq, m_c);
  qp.H = random_spd(rng, n, 100.0);
  qp.g = rng.vector(n);
  const Vector z0 = rng.vector(n);
  qp.A_eq = rng.matrix(m_eq, n);
  qp.b_eq = qp.A_eq * z0;
  qp.C = rng.matrix(m_c, n);
  Vector combo = Vector::Zero(n);
  double bound = 0.0;
  for (Index i = 0; i < k; ++i) {
    const double alpha = rng.uniform(0.2, 2.0);
    if (rng.integer(0, 2) == 0) {  // use a variable bound as one of the rows
      const Index j = rng.integer(0, static_cast<int>(n) - 1);
      qp.C.row(i).setZero();
      if (std::isfinite(qp.z_ub(j))) {  // already used: keep a general row instead
        qp.C.row(i) = rng.vector(n).transpose();
      } else {
        qp.z_ub(j) = z0(j) + rng.uniform(0.0, 1.0);
        combo(j) += alpha;
        bound += alpha * qp.z_ub(j);
        continue;
      }
    }
    qp.c_ub(i) = qp.C.row(i).dot(z0) + rng.uniform(0.0, 1.0);
    combo += alpha * qp.C.row(i).transpose();
    bound += alpha * qp.c_ub(i);
  }
  // Equalities: the combination may use them with either sign.
  for (Index i = 0; i < m_eq; ++i) {
    const double alpha = rng.uniform(-1.0, 1.0);
    combo += alpha * qp.A_eq.row(i).transpose();
    bound += alpha * qp.b_eq(i);
  }
  qp.C.row(k) = combo.transpose();
  qp.c_lb(k) = bound + rng.uniform(0.01, 1.0);
  for (Index i = k + 1; i < m_c; ++i) {  // extra feasible-looking rows
    const double v = qp.C.row(i).dot(z0);
    qp.c_lb(i) = v - rng.uniform(0.1, 2.0);
    qp.c_ub(i) = v + rng.uniform(0.1, 2.0);
  }
  return qp;
}

}  // namespace trackmpc::qp::test

namespace trackmpc::qp::test {

/// Random OcpQp with per-stage dimensions drawn in [1, max_nx] x [1, max_nu] (variable dims),
/// strictly convex after condensing (R_k ≻ 0 through a PSD joint stage Hessian + diag(0, I)).
/// A feasible trajectory is chosen first; with `inequalities` the bounds are placed around it
/// (some tight, some loose, some infinite), otherwise only equality general constraints
/// g_lb = g_ub = D x + E u of that trajectory are set (at most `max_eq` of them in total).
struct RandomOcp {
  OcpQp qp;
  std::vector<Vector> x, u;  // the feasible trajectory
};

inline RandomOcp random_ocp(Rng& rng, int N, int max_nx, int max_nu, bool inequalities,
                            int max_eq = 3) {
  std::vector<StageDims> dims(static_cast<std::size_t>(N) + 1);
  int budget = max_eq;
  for (int k = 0; k <= N; ++k) {
    auto& d = dims[static_cast<std::size_t>(k)];
    d.nx = rng.integer(1, max_nx);
    d.nu = k < N ? rng.integer(1, max_nu) : 0;
    const int ng = rng.integer(0, 2);
    d.ng = inequalities ? ng : std::min(ng, budget);
    if (!inequalities) budget -= static_cast<int>(d.ng);
  }
  RandomOcp out;
  OcpQp& qp = out.qp;
  qp = OcpQp(dims);
  out.x.resize(dims.size());
  out.u.resize(dims.size());
  qp.x0 = rng.vector(dims[0].nx);
  out.x[0] = qp.x0;
  for (std::size_t k = 0; k < dims.size(); ++k) {
    const Index nx = dims[k].nx, nu = dims[k].nu, ng = dims[k].ng;
    const Matrix F = rng.matrix(nx + nu, nx + nu);
    Matrix W = 0.5 * F * F.transpose();
    W.bottomRightCorner(nu, nu) += 0.5 * Matrix::Identity(nu, nu);
    qp.Q[k] = W.topLeftCorner(nx, nx);
    qp.S[k] = W.bottomLeftCorner(nu, nx);
    qp.R[k] = W.bottomRightCorner(nu, nu);
    qp.q[k] = rng.vector(nx);
    qp.r[k] = rng.vector(nu);
    qp.D[k] = rng.matrix(ng, nx);
    qp.E[k] = rng.matrix(ng, nu);
    out.u[k] = 0.5 * rng.vector(nu);
    if (k + 1 < dims.size()) {
      qp.A[k] = 0.6 * rng.matrix(dims[k + 1].nx, nx);
      qp.B[k] = rng.matrix(dims[k + 1].nx, nu);
      qp.b[k] = 0.1 * rng.vector(dims[k + 1].nx);
      out.x[k + 1] = qp.A[k] * out.x[k] + qp.B[k] * out.u[k] + qp.b[k];
    }
  }
  auto around = [&](double v, double& lb, double& ub) {
    const int kind = rng.integer(0, 5);
    lb = kind == 0 ? -kInf : v - (kind == 1 ? 0.0 : rng.uniform(0.05, 1.0));
    ub = kind == 5 ? kInf : v + (kind == 2 ? 0.0 : rng.uniform(0.05, 1.0));
    if (kind == 3) {  // unbounded
      lb = -kInf;
      ub = kInf;
    }
  };
  for (std::size_t k = 0; k < dims.size(); ++k) {
    const Vector gv = qp.D[k] * out.x[k] + qp.E[k] * out.u[k];
    if (!inequalities) {
      qp.g_lb[k] = gv;
      qp.g_ub[k] = gv;
      continue;
    }
    for (Index i = 0; i < dims[k].ng; ++i) around(gv(i), qp.g_lb[k](i), qp.g_ub[k](i));
    for (Index i = 0; i < dims[k].nu; ++i) around(out.u[k](i), qp.u_lb[k](i), qp.u_ub[k](i));
    if (k > 0) {
      for (Index i = 0; i < dims[k].nx; ++i) around(out.x[k](i), qp.x_lb[k](i), qp.x_ub[k](i));
    }
  }
  return out;
}

/// KKT residuals of an OcpQp solution with the Lagrangian
/// L = J + Σ pi_kᵀ(A_k x_k + B_k u_k + b_k − x_{k+1}) + Σ lam_xᵀx + lam_uᵀu + lam_gᵀ(Dx + Eu),
/// recomputed from the data (absolute values; the random problems are O(1)).
inline Kkt ocp_kkt_residuals(const OcpQp& qp, const OcpQpSolution& s) {
  Kkt k;
  const std::size_t n_stages = qp.dims.size(), N = n_stages - 1;
  double dyn = (s.x[0] - qp.x0).lpNorm<Eigen::Infinity>();
  auto bounds = [&](const Vector& v, const Vector& lb, const Vector& ub, const Vector& lam) {
    for (Index i = 0; i < v.size(); ++i) {
      k.primal = std::max(k.primal, std::max(lb(i) - v(i), v(i) - ub(i)));
      if (lam(i) > 0) {
        if (!std::isfinite(ub(i)))
          k.dual_sign = std::max(k.dual_sign, lam(i));
        else
          k.complementarity = std::max(k.complementarity, lam(i) * std::abs(ub(i) - v(i)));
      } else if (lam(i) < 0) {
        if (!std::isfinite(lb(i)))
          k.dual_sign = std::max(k.dual_sign, -lam(i));
        else
          k.complementarity = std::max(k.complementarity, -lam(i) * std::abs(v(i) - lb(i)));
      }
    }
  };
  for (std::size_t j = 0; j < n_stages; ++j) {
    if (j < N) {
      dyn = std::max(
          dyn,
          (qp.A[j] * s.x[j] + qp.B[j] * s.u[j] + qp.b[j] - s.x[j + 1]).lpNorm<Eigen::Infinity>());
      Vector ru = qp.R[j] * s.u[j] + qp.S[j] * s.x[j] + qp.r[j] + qp.B[j].transpose() * s.pi[j] +
                  s.lam_u[j] + qp.E[j].transpose() * s.lam_g[j];
      if (ru.size()) k.stationarity = std::max(k.stationarity, ru.lpNorm<Eigen::Infinity>());
      bounds(s.u[j], qp.u_lb[j], qp.u_ub[j], s.lam_u[j]);
    }
    if (j >= 1) {
      Vector rx = qp.Q[j] * s.x[j] + qp.S[j].transpose() * s.u[j] + qp.q[j] - s.pi[j - 1] +
                  s.lam_x[j] + qp.D[j].transpose() * s.lam_g[j];
      if (j < N) rx += qp.A[j].transpose() * s.pi[j];
      if (rx.size()) k.stationarity = std::max(k.stationarity, rx.lpNorm<Eigen::Infinity>());
      bounds(s.x[j], qp.x_lb[j], qp.x_ub[j], s.lam_x[j]);
    }
    bounds(qp.D[j] * s.x[j] + qp.E[j] * s.u[j], qp.g_lb[j], qp.g_ub[j], s.lam_g[j]);
  }
  k.primal = std::max(k.primal, dyn);
  return k;
}

}  // namespace trackmpc::qp::test
