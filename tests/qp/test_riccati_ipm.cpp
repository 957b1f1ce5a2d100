// RiccatiIpm: KKT conditions recomputed here from the data, cross-checks against a dense KKT
// solve, infeasible and unbounded problems by construction, the MPC-for-tracking structure,
// real-time contract (no allocation), bad input.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "ipm_test_problems.hpp"
#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/qp/riccati_ipm.hpp"

using namespace trackmpc;
using namespace trackmpc::qp;
using namespace trackmpc::qp::ipmtest;

namespace {

constexpr double kKktTol = 1e-8;

void expect_kkt(const OcpQp& qp, RiccatiIpm& ipm, const std::string& what) {
  const Status st = ipm.solve(qp);
  ASSERT_EQ(st, Status::Optimal) << what << ": " << to_string(st) << " after "
                                 << ipm.info().iterations << " iterations";
  const Kkt r = kkt(qp, ipm.solution());
  EXPECT_LE(r.max(), kKktTol) << what << ": " << r.str();
  EXPECT_NEAR(ipm.info().objective, objective(qp, ipm.solution()),
              1e-9 * (1 + std::abs(ipm.info().objective)));
  EXPECT_LE(ipm.info().primal_residual, kKktTol) << what;
  EXPECT_LE(ipm.info().dual_residual, kKktTol) << what;
}

// Equality-only OcpQp solved by a dense KKT system in z = (u_0, x_1, u_1, ..., x_N).
struct DenseKkt {
  Vector z;
  std::vector<Vector> x, u;
};

DenseKkt dense_equality_solve(const OcpQp& qp) {
  const Index N = qp.horizon();
  std::vector<Index> ox(qp.dims.size()), ou(qp.dims.size());
  Index nz = 0;
  for (Index k = 0; k <= N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    ou[kk] = nz;
    nz += qp.dims[kk].nu;
    ox[kk] = nz;
    if (k > 0) nz += qp.dims[kk].nx;
  }
  Index neq = 0;
  for (Index k = 0; k <= N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    if (k < N) neq += qp.dims[kk + 1].nx;
    neq += qp.dims[kk].ng;
  }
  Matrix H = Matrix::Zero(nz, nz), C = Matrix::Zero(neq, nz);
  Vector g = Vector::Zero(nz), e = Vector::Zero(neq);
  Index row = 0;
  for (Index k = 0; k <= N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const Index nx = qp.dims[kk].nx, nu = qp.dims[kk].nu, ng = qp.dims[kk].ng;
    // ½ zᵀHz + gᵀz with x_0 = x0 a constant.
    H.block(ou[kk], ou[kk], nu, nu) += qp.R[kk];
    g.segment(ou[kk], nu) += qp.r[kk];
    if (k > 0) {
      H.block(ox[kk], ox[kk], nx, nx) += qp.Q[kk];
      H.block(ou[kk], ox[kk], nu, nx) += qp.S[kk];
      H.block(ox[kk], ou[kk], nx, nu) += qp.S[kk].transpose();
      g.segment(ox[kk], nx) += qp.q[kk];
    } else {
      g.segment(ou[kk], nu) += qp.S[kk] * qp.x0;
    }
    if (k < N) {
      const Index n1 = qp.dims[kk + 1].nx;
      C.block(row, ou[kk], n1, nu) = qp.B[kk];
      C.block(row, ox[kk + 1], n1, n1) = -Matrix::Identity(n1, n1);
      e.segment(row, n1) = -qp.b[kk];
      if (k > 0)
        C.block(row, ox[kk], n1, nx) = qp.A[kk];
      else
        e.segment(row, n1) -= qp.A[kk] * qp.x0;
      row += n1;
    }
    C.block(row, ou[kk], ng, nu) = qp.E[kk];
    e.segment(row, ng) = qp.g_lb[kk];
    if (k > 0)
      C.block(row, ox[kk], ng, nx) = qp.D[kk];
    else
      e.segment(row, ng) -= qp.D[kk] * qp.x0;
    row += ng;
  }
  Matrix K = Matrix::Zero(nz + neq, nz + neq);
  K.topLeftCorner(nz, nz) = H;
  K.topRightCorner(nz, neq) = C.transpose();
  K.bottomLeftCorner(neq, nz) = C;
  Vector rhs(nz + neq);
  rhs << -g, e;
  const Vector sol = K.fullPivLu().solve(rhs);
  DenseKkt out;
  out.z = sol.head(nz);
  out.x.resize(qp.dims.size());
  out.u.resize(qp.dims.size());
  for (Index k = 0; k <= N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    out.u[kk] = out.z.segment(ou[kk], qp.dims[kk].nu);
    out.x[kk] = k == 0 ? qp.x0 : Vector(out.z.segment(ox[kk], qp.dims[kk].nx));
  }
  return out;
}

}  // namespace

TEST(RiccatiIpm, RandomFeasibleKkt) {
  Rng rng(20261214);
  for (int c = 0; c < 600; ++c) {
    const OcpQp qp = random_feasible(rng);
    RiccatiIpm ipm(qp);
    expect_kkt(qp, ipm, "case " + std::to_string(c));
    if (HasFatalFailure()) return;
  }
}

TEST(RiccatiIpm, RandomFeasibleManyEqualities) {
  Rng rng(7);
  RandomOptions o;
  o.p_equality = 0.5;
  o.ng_max = 3;
  o.p_active = 0.5;
  for (int c = 0; c < 300; ++c) {
    const OcpQp qp = random_feasible(rng, o);
    RiccatiIpm ipm(qp);
    expect_kkt(qp, ipm, "case " + std::to_string(c));
    if (HasFatalFailure()) return;
  }
}

TEST(RiccatiIpm, IllConditionedHessians) {
  Rng rng(11);
  RandomOptions o;
  o.cond = 1e3;  // eigenvalues in [1e-3, 1e3]: condition numbers up to 1e6
  for (int c = 0; c < 200; ++c) {
    const OcpQp qp = random_feasible(rng, o);
    RiccatiIpm ipm(qp);
    expect_kkt(qp, ipm, "case " + std::to_string(c));
    if (HasFatalFailure()) return;
  }
}

TEST(RiccatiIpm, SeverelyIllConditionedNeverWrong) {
  // Condition numbers up to 1e8: nearly all solve to 1e-9; a failure must be reported as a
  // failure (never a wrong Optimal).
  Rng rng(11);
  RandomOptions o;
  o.cond = 1e4;
  int optimal = 0;
  const int cases = 200;
  for (int c = 0; c < cases; ++c) {
    const OcpQp qp = random_feasible(rng, o);
    RiccatiIpm ipm(qp);
    const Status st = ipm.solve(qp);
    if (st == Status::Optimal) {
      ++optimal;
      EXPECT_LE(kkt(qp, ipm.solution()).max(), kKktTol) << "case " << c;
    } else {
      EXPECT_TRUE(st == Status::NumericalFailure || st == Status::MaxIterations)
          << "case " << c << ": " << to_string(st);
    }
  }
  EXPECT_GE(optimal, cases - 4);
}

TEST(RiccatiIpm, SingularHessiansBoxed) {
  Rng rng(13);
  RandomOptions o;
  o.p_singular = 1.0;  // every stage Hessian rank deficient (LP-like directions), all boxed
  for (int c = 0; c < 200; ++c) {
    const OcpQp qp = random_feasible(rng, o);
    RiccatiIpm ipm(qp);
    expect_kkt(qp, ipm, "case " + std::to_string(c));
    if (HasFatalFailure()) return;
  }
}

TEST(RiccatiIpm, EqualityOnlyMatchesDenseKkt) {
  Rng rng(17);
  RandomOptions o;
  o.p_bound = 0.0;
  o.p_equality = 1.0;
  o.ng_max = 1;
  o.p_singular = 0.0;
  int compared = 0;
  for (int c = 0; c < 300; ++c) {
    const OcpQp qp = random_feasible(rng, o);
    RiccatiIpm ipm(qp);
    expect_kkt(qp, ipm, "case " + std::to_string(c));
    if (HasFatalFailure()) return;
    const DenseKkt ref = dense_equality_solve(qp);
    for (std::size_t k = 0; k < qp.dims.size(); ++k) {
      const double scale = 1.0 + ref.x[k].lpNorm<Eigen::Infinity>();
      EXPECT_LE((ipm.solution().x[k] - ref.x[k]).lpNorm<Eigen::Infinity>(), 1e-8 * scale);
      if (ref.u[k].size()) {
        EXPECT_LE((ipm.solution().u[k] - ref.u[k]).lpNorm<Eigen::Infinity>(), 1e-8 * scale);
      }
    }
    ++compared;
  }
  EXPECT_EQ(compared, 300);
}

TEST(RiccatiIpm, DegenerateDuplicateRowsAndRedundantEqualities) {
  Rng rng(19);
  for (int c = 0; c < 150; ++c) {
    OcpQp base = random_feasible(rng);
    // Duplicate every general row (identical constraints) and add a redundant equality
    // D x + E u = value twice at stage 1.
    std::vector<StageDims> dims = base.dims;
    for (auto& d : dims) d.ng = 2 * d.ng + 2;
    OcpQp qp(dims);
    qp.x0 = base.x0;
    for (std::size_t k = 0; k < dims.size(); ++k) {
      if (k + 1 < dims.size()) {
        qp.A[k] = base.A[k];
        qp.B[k] = base.B[k];
        qp.b[k] = base.b[k];
      }
      qp.Q[k] = base.Q[k];
      qp.S[k] = base.S[k];
      qp.R[k] = base.R[k];
      qp.q[k] = base.q[k];
      qp.r[k] = base.r[k];
      qp.x_lb[k] = base.x_lb[k];
      qp.x_ub[k] = base.x_ub[k];
      qp.u_lb[k] = base.u_lb[k];
      qp.u_ub[k] = base.u_ub[k];
      const Index g0 = base.dims[k].ng;
      qp.D[k] << base.D[k], base.D[k], Matrix::Zero(2, base.dims[k].nx);
      qp.E[k] << base.E[k], base.E[k], Matrix::Zero(2, base.dims[k].nu);
      qp.g_lb[k] << base.g_lb[k], base.g_lb[k], Vector::Constant(2, -kInf);
      qp.g_ub[k] << base.g_ub[k], base.g_ub[k], Vector::Constant(2, kInf);
      (void)g0;
    }
    // A redundant pair of equalities at stage 0 on u: e1ᵀu = v twice (solution value unknown
    // in advance, so fix it to a feasible value of the original problem: solve it first).
    RiccatiIpm base_ipm(base);
    ASSERT_EQ(base_ipm.solve(base), Status::Optimal);
    const std::size_t k0 = 0;
    if (dims[k0].nu > 0) {
      const Index r0 = qp.dims[k0].ng - 2;
      for (Index r = r0; r < r0 + 2; ++r) {
        qp.E[k0](r, 0) = 1.0;
        qp.g_lb[k0](r) = qp.g_ub[k0](r) = base_ipm.solution().u[k0](0);
      }
    }
    RiccatiIpm ipm(qp);
    expect_kkt(qp, ipm, "case " + std::to_string(c));
    if (HasFatalFailure()) return;
    // Adding the optimal value of u_0(0) as an equality does not change the optimum.
    EXPECT_NEAR(ipm.info().objective, base_ipm.info().objective,
                1e-7 * (1 + std::abs(base_ipm.info().objective)));
  }
}

TEST(RiccatiIpm, InfeasibleThroughDynamics) {
  // |u_k| <= 1 bounds the reachable set; a row a ᵀx_N >= support + margin cannot be met.
  Rng rng(23);
  int detected = 0;
  const int cases = 150;
  for (int c = 0; c < cases; ++c) {
    RandomOptions o;
    o.varying_dims = false;
    o.ng_max = 0;
    o.p_bound = 0.0;
    OcpQp base = random_feasible(rng, o);
    const Index N = base.horizon();
    std::vector<StageDims> dims = base.dims;
    dims[static_cast<std::size_t>(N)].ng = 1;
    OcpQp qp(dims);
    qp.x0 = base.x0;
    for (std::size_t k = 0; k < dims.size(); ++k) {
      if (k + 1 < dims.size()) {
        qp.A[k] = base.A[k];
        qp.B[k] = base.B[k];
        qp.b[k] = base.b[k];
        qp.u_lb[k].setConstant(-1.0);
        qp.u_ub[k].setConstant(1.0);
      }
      qp.Q[k] = base.Q[k];
      qp.S[k] = base.S[k];
      qp.R[k] = base.R[k];
      qp.q[k] = base.q[k];
      qp.r[k] = base.r[k];
    }
    const Vector a = rng.vector(dims.back().nx);
    // aᵀx_N = aᵀΦ_N x0 + Σ aᵀΦ_{k+1,N}(B_k u_k + b_k), with Φ the state transition products.
    Vector h = a;  // h_k = Φᵀ a
    double sup = 0.0;
    for (Index k = N - 1; k >= 0; --k) {
      const std::size_t kk = static_cast<std::size_t>(k);
      sup += (qp.B[kk].transpose() * h).lpNorm<1>() + h.dot(qp.b[kk]);
      h = qp.A[kk].transpose() * h;
    }
    sup += h.dot(qp.x0);
    const double margin = rng.uniform(0.01, 1.0);
    qp.D.back().row(0) = a.transpose();
    qp.g_lb.back()(0) = sup + margin;
    if (rng.chance(0.5)) qp.g_ub.back()(0) = sup + margin + 1.0;
    RiccatiIpm ipm(qp);
    const Status st = ipm.solve(qp);
    EXPECT_EQ(st, Status::PrimalInfeasible) << "case " << c << ": " << to_string(st);
    if (st == Status::PrimalInfeasible) ++detected;
  }
  EXPECT_EQ(detected, cases);
}

TEST(RiccatiIpm, InfeasibleContradictoryEqualities) {
  Rng rng(29);
  for (int c = 0; c < 100; ++c) {
    RandomOptions o;
    o.varying_dims = false;
    OcpQp base = random_feasible(rng, o);
    std::vector<StageDims> dims = base.dims;
    const std::size_t k =
        static_cast<std::size_t>(rng.integer(1, static_cast<int>(base.horizon())));
    dims[k].ng += 2;
    OcpQp qp(dims);
    qp.x0 = base.x0;
    for (std::size_t j = 0; j < dims.size(); ++j) {
      if (j + 1 < dims.size()) {
        qp.A[j] = base.A[j];
        qp.B[j] = base.B[j];
        qp.b[j] = base.b[j];
      }
      qp.Q[j] = base.Q[j];
      qp.S[j] = base.S[j];
      qp.R[j] = base.R[j];
      qp.q[j] = base.q[j];
      qp.r[j] = base.r[j];
      qp.x_lb[j] = base.x_lb[j];
      qp.x_ub[j] = base.x_ub[j];
      qp.u_lb[j] = base.u_lb[j];
      qp.u_ub[j] = base.u_ub[j];
      const Index extra = j == k ? 2 : 0;
      qp.D[j].topRows(base.dims[j].ng) = base.D[j];
      qp.E[j].topRows(base.dims[j].ng) = base.E[j];
      qp.g_lb[j].head(base.dims[j].ng) = base.g_lb[j];
      qp.g_ub[j].head(base.dims[j].ng) = base.g_ub[j];
      if (extra) {
        // dᵀx = 0 and dᵀx = 1 at the same stage.
        const Vector d = rng.vector(dims[j].nx);
        const Index g = base.dims[j].ng;
        qp.D[j].row(g) = d.transpose();
        qp.D[j].row(g + 1) = d.transpose();
        qp.E[j].row(g).setZero();
        qp.E[j].row(g + 1).setZero();
        qp.g_lb[j](g) = qp.g_ub[j](g) = 0.0;
        qp.g_lb[j](g + 1) = qp.g_ub[j](g + 1) = 1.0;
      }
    }
    RiccatiIpm ipm(qp);
    const Status st = ipm.solve(qp);
    EXPECT_EQ(st, Status::PrimalInfeasible) << "case " << c << ": " << to_string(st);
  }
}

TEST(RiccatiIpm, DualInfeasibleUnbounded) {
  // Zero Hessian on u with a linear cost and no bound on u: unbounded below.
  Rng rng(31);
  for (int c = 0; c < 100; ++c) {
    RandomOptions o;
    o.p_bound = 0.3;
    o.p_singular = 0.0;
    OcpQp qp = random_feasible(rng, o);
    const std::size_t k =
        static_cast<std::size_t>(rng.integer(0, static_cast<int>(qp.horizon()) - 1));
    qp.R[k].setZero();
    qp.S[k].setZero();
    qp.r[k].setZero();
    qp.r[k](0) = rng.chance(0.5) ? 1.0 : -1.0;
    qp.u_lb[k](0) = -kInf;
    qp.u_ub[k](0) = kInf;
    // u_k(0) must not enter the dynamics or any row, or it would be bounded through them.
    qp.B[k].col(0).setZero();
    qp.E[k].col(0).setZero();
    RiccatiIpm ipm(qp);
    const Status st = ipm.solve(qp);
    EXPECT_EQ(st, Status::DualInfeasible) << "case " << c << ": " << to_string(st);
  }
}

namespace {
TrackingData double_integrator(int N) {
  TrackingData d;
  d.A = (Matrix(2, 2) << 1, 1, 0, 1).finished();
  d.B = (Matrix(2, 2) << 0, 0.5, 1, 0.5).finished();
  d.Q = Matrix::Identity(2, 2);
  d.R = Matrix::Identity(2, 2);
  d.T = 100.0 * Matrix::Identity(2, 2);
  d.xmin = Vector::Constant(2, -5.0);
  d.xmax = Vector::Constant(2, 5.0);
  d.umin = Vector::Constant(2, -0.3);
  d.umax = Vector::Constant(2, 0.3);
  d.N = N;
  return d;
}
}  // namespace

TEST(RiccatiIpm, TrackingTerminalEqualityClosedLoop) {
  // The seed's double integrator (theory.md B.1), MPC for tracking with terminal equality
  // x(N) = x_s and the steady-state equations at stage N: the problem class where HPIPM's
  // speed mode fails. Closed loop x⁺ = A x + B u*(0), r = 4.5 then -2; every solve must be
  // optimal with KKT residuals below 1e-8.
  for (int N : {3, 10}) {
    const TrackingData d = double_integrator(N);
    Vector x = (Vector(2) << 2.91, N == 3 ? -1.40 : -1.83).finished();
    Vector target = (Vector(2) << 4.5, 0.0).finished();
    OcpQp qp = tracking_qp(d, x, target);
    RiccatiIpm ipm(qp);
    for (int step = 0; step < 60; ++step) {
      if (step == 30) target(0) = -2.0;
      qp = tracking_qp(d, x, target);
      expect_kkt(qp, ipm, "N " + std::to_string(N) + " step " + std::to_string(step));
      if (HasFatalFailure()) return;
      x = d.A * x + d.B * ipm.solution().u[0].head(2);
    }
    // Converged to the admissible steady state nearest -2 (x_s = (-2, 0) is admissible).
    EXPECT_NEAR(x(0), -2.0, 1e-3) << "N " << N;
  }
}

TEST(RiccatiIpm, RandomTrackingProblemsWithTheta) {
  Rng rng(37);
  for (int c = 0; c < 150; ++c) {
    TrackingData d;
    const int n = rng.integer(1, 4), m = rng.integer(1, 3);
    d.A = rng.matrix(n, n) * (1.2 / std::sqrt(double(n)));
    d.B = rng.matrix(n, m);
    d.Q = Matrix::Identity(n, n);
    d.R = 0.1 * Matrix::Identity(m, m);
    d.T = 10.0 * Matrix::Identity(n, n);
    d.xmin = Vector::Constant(n, -10.0);
    d.xmax = Vector::Constant(n, 10.0);
    d.umin = Vector::Constant(m, -5.0);
    d.umax = Vector::Constant(m, 5.0);
    d.N = rng.integer(n + 1, 12);
    const OcpQp qp = tracking_qp(d, 0.5 * rng.vector(n), 3.0 * rng.vector(n));
    RiccatiIpm ipm(qp);
    expect_kkt(qp, ipm, "case " + std::to_string(c));
    if (HasFatalFailure()) return;
  }
}

TEST(RiccatiIpm, EpigraphVariablesWithLinearCost) {
  // 1-norm offset cost α 1ᵀt with -t <= x_s - x_t <= t (theory.md A.3): the epigraph variables
  // have a zero Hessian and are carried as extra inputs/states like θ.
  Rng rng(41);
  for (int c = 0; c < 60; ++c) {
    const TrackingData d = double_integrator(rng.integer(3, 8));
    const Vector x0 = (Vector(2) << rng.uniform(-2, 2), rng.uniform(-0.5, 0.5)).finished();
    const Vector xt = (Vector(2) << rng.uniform(-6, 6), 0.0).finished();
    OcpQp base = tracking_qp(d, x0, xt);
    // Extend θ by t (2 entries): stage 0 inputs, later states; rows at stage N.
    std::vector<StageDims> dims = base.dims;
    const Index N = base.horizon();
    dims[0].nu += 2;
    for (Index k = 1; k <= N; ++k) dims[static_cast<std::size_t>(k)].nx += 2;
    dims.back().ng += 4;
    OcpQp qp(dims);
    qp.x0 = x0;
    for (Index k = 0; k <= N; ++k) {
      const std::size_t kk = static_cast<std::size_t>(k);
      const Index nx0 = base.dims[kk].nx, nu0 = base.dims[kk].nu;
      qp.Q[kk].topLeftCorner(nx0, nx0) = base.Q[kk];
      qp.S[kk].topLeftCorner(nu0, nx0) = base.S[kk];
      qp.R[kk].topLeftCorner(nu0, nu0) = base.R[kk];
      qp.q[kk].head(nx0) = base.q[kk];
      qp.r[kk].head(nu0) = base.r[kk];
      qp.x_lb[kk].head(nx0) = base.x_lb[kk];
      qp.x_ub[kk].head(nx0) = base.x_ub[kk];
      qp.u_lb[kk].head(nu0) = base.u_lb[kk];
      qp.u_ub[kk].head(nu0) = base.u_ub[kk];
      if (k < N) {
        const Index nx1 = base.dims[kk + 1].nx;
        qp.A[kk].topLeftCorner(nx1, nx0) = base.A[kk];
        qp.B[kk].topLeftCorner(nx1, nu0) = base.B[kk];
        if (k == 0)
          qp.B[kk].bottomRightCorner(2, 2).setIdentity();
        else
          qp.A[kk].bottomRightCorner(2, 2).setIdentity();
      }
      if (k == N) {
        // Replace the quadratic offset cost by α 1ᵀt; rows x_s - t <= x_t <= x_s + t.
        qp.Q[kk].topLeftCorner(nx0, nx0) = base.Q[kk];
        const Index g0 = base.dims[kk].ng;
        qp.D[kk].topLeftCorner(g0, nx0) = base.D[kk];
        qp.g_lb[kk].head(g0) = base.g_lb[kk];
        qp.g_ub[kk].head(g0) = base.g_ub[kk];
        const Index nxq = qp.dims[kk].nx;
        qp.q[kk].tail(2).setConstant(50.0);
        for (Index i = 0; i < 2; ++i) {
          qp.D[kk](g0 + i, 2 + i) = 1.0;  // x_s,i - t_i <= x_t,i
          qp.D[kk](g0 + i, nxq - 2 + i) = -1.0;
          qp.g_ub[kk](g0 + i) = xt(i);
          qp.D[kk](g0 + 2 + i, 2 + i) = 1.0;  // x_s,i + t_i >= x_t,i
          qp.D[kk](g0 + 2 + i, nxq - 2 + i) = 1.0;
          qp.g_lb[kk](g0 + 2 + i) = xt(i);
        }
      }
    }
    // Remove the quadratic offset cost of tracking_qp (it lives in Q_N's θ block).
    {
      const std::size_t kk = static_cast<std::size_t>(N);
      const TrackingData dd = d;
      qp.Q[kk].block(2, 2, 2, 2) -= 2.0 * dd.T;
      qp.q[kk].segment(2, 2).setZero();
    }
    RiccatiIpm ipm(qp);
    expect_kkt(qp, ipm, "case " + std::to_string(c));
    if (HasFatalFailure()) return;
    // Exact penalty (theory.md A.3): for large α the steady state reaches the target when the
    // target itself is admissible (|x_t| <= 0.99·5) and reachable.
  }
}

TEST(RiccatiIpm, ZeroAllocationsOver1000Solves) {
  Rng rng(43);
  const TrackingData d = double_integrator(10);
  Vector x = (Vector(2) << 2.91, -1.83).finished();
  Vector target = (Vector(2) << 4.5, 0.0).finished();
  OcpQp qp = tracking_qp(d, x, target);
  RiccatiIpm ipm(qp);
  OcpQp qp2 = random_feasible(rng);
  RiccatiIpm ipm2(qp2);
  int optimal = 0;
  Vector xn(2);
  test::AllocationCounter counter;
  for (int i = 0; i < 500; ++i) {
    qp.x0 = x;
    if (ipm.solve(qp) == Status::Optimal) ++optimal;
    xn.noalias() = d.A * x;
    xn.noalias() += d.B * ipm.solution().u[0].head(2);
    x = xn;
  }
  for (int i = 0; i < 500; ++i) {
    qp2.q[0](0) = 0.001 * i;
    if (ipm2.solve(qp2) == Status::Optimal) ++optimal;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(optimal, 1000);
}

TEST(RiccatiIpm, WarmStartGivesSameSolution) {
  Rng rng(47);
  RandomOptions o;
  o.p_singular = 0.0;  // unique solutions
  for (int c = 0; c < 50; ++c) {
    OcpQp qp = random_feasible(rng, o);
    QpSettings cold;
    cold.warm_start = false;
    RiccatiIpm a(qp, cold), b(qp);
    ASSERT_EQ(a.solve(qp), Status::Optimal);
    ASSERT_EQ(b.solve(qp), Status::Optimal);
    qp.q.back() *= 1.01;
    ASSERT_EQ(a.solve(qp), Status::Optimal);
    ASSERT_EQ(b.solve(qp), Status::Optimal);  // warm (shifted) start
    for (std::size_t k = 0; k < qp.dims.size(); ++k) {
      EXPECT_LE((a.solution().x[k] - b.solution().x[k]).lpNorm<Eigen::Infinity>(), 1e-7);
    }
    ASSERT_TRUE(b.set_primal_guess(a.solution()));
    ASSERT_EQ(b.solve(qp), Status::Optimal);
    EXPECT_LE(kkt(qp, b.solution()).max(), kKktTol);
  }
}

TEST(RiccatiIpm, BadInput) {
  Rng rng(53);
  OcpQp qp = random_feasible(rng);
  RiccatiIpm ipm(qp);
  ASSERT_EQ(ipm.solve(qp), Status::Optimal);
  OcpQp bad = qp;
  bad.x0(0) = std::nan("");
  EXPECT_EQ(ipm.solve(bad), Status::InvalidInput);
  EXPECT_EQ(ipm.info().status, Status::InvalidInput);
  bad = qp;
  bad.q[1](0) = std::nan("");
  EXPECT_EQ(ipm.solve(bad), Status::InvalidInput);
  bad = qp;
  bad.A[0](0, 0) = kInf;
  EXPECT_EQ(ipm.solve(bad), Status::InvalidInput);
  bad = qp;
  bad.u_lb[0](0) = 1.0;
  bad.u_ub[0](0) = 0.0;
  EXPECT_EQ(ipm.solve(bad), Status::InvalidInput);
  bad = qp;
  bad.u_lb[0](0) = std::nan("");
  EXPECT_EQ(ipm.solve(bad), Status::InvalidInput);
  bad = qp;
  bad.x0.resize(bad.x0.size() + 1);
  bad.x0.setZero();
  EXPECT_EQ(ipm.solve(bad), Status::InvalidInput);
  // Still usable afterwards.
  EXPECT_EQ(ipm.solve(qp), Status::Optimal);

  // Inconsistent dimensions are rejected at construction, naming the item.
  OcpQp wrong = qp;
  wrong.Q[1].resize(wrong.Q[1].rows() + 1, wrong.Q[1].cols() + 1);
  wrong.Q[1].setZero();
  try {
    RiccatiIpm bad_ipm(wrong);
    FAIL() << "no exception";
  } catch (const DimensionError& e) {
    EXPECT_NE(std::string(e.what()).find("Q[1]"), std::string::npos) << e.what();
  }
  OcpQp indefinite = qp;
  indefinite.Q[1] = -Matrix::Identity(qp.dims[1].nx, qp.dims[1].nx);
  EXPECT_THROW(RiccatiIpm bad2(indefinite), InvalidArgument);
  RiccatiIpmOptions opt;
  opt.reg_equality = 0.0;
  EXPECT_THROW(RiccatiIpm bad3(qp, {}, opt), InvalidArgument);
}

TEST(RiccatiIpm, IterationAndTimeLimits) {
  Rng rng(59);
  OcpQp qp = random_feasible(rng);
  QpSettings s;
  s.max_iterations = 1;
  RiccatiIpm ipm(qp, s);
  EXPECT_EQ(ipm.solve(qp), Status::MaxIterations);
  EXPECT_EQ(ipm.info().iterations, 1);
  ipm.settings().max_iterations = 200;
  ipm.settings().time_limit_us = 1e-3;  // 1 ns: expires before the first iteration completes
  EXPECT_EQ(ipm.solve(qp), Status::TimeLimit);
  ipm.settings().time_limit_us = 0.0;
  EXPECT_EQ(ipm.solve(qp), Status::Optimal);
}
