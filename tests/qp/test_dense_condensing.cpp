#include <gtest/gtest.h>

#include <algorithm>

#include <Eigen/LU>

#include "qp_test_util.hpp"
#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"

namespace trackmpc::qp {
namespace {

using test::Rng;

// Direct solve of an equality-only OcpQp through its full (sparse-as-dense) KKT system over
// X = (x_0..x_N, u_0..u_{N-1}), independent of the condensing code.
struct DirectSolution {
  std::vector<Vector> x, u, pi, lam_g;
};

DirectSolution direct_kkt(const OcpQp& qp) {
  const std::size_t n_stages = qp.dims.size(), N = n_stages - 1;
  std::vector<Index> xo(n_stages), uo(n_stages), go(n_stages), po(N);
  Index nv = 0;
  for (std::size_t k = 0; k < n_stages; ++k) xo[k] = nv, nv += qp.dims[k].nx;
  for (std::size_t k = 0; k < n_stages; ++k) uo[k] = nv, nv += qp.dims[k].nu;
  Index nc = qp.dims[0].nx;  // x_0 = x0
  for (std::size_t k = 0; k < N; ++k) po[k] = nc, nc += qp.dims[k + 1].nx;
  for (std::size_t k = 0; k < n_stages; ++k) go[k] = nc, nc += qp.dims[k].ng;
  Matrix K = Matrix::Zero(nv + nc, nv + nc);
  Vector rhs = Vector::Zero(nv + nc);
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index nx = qp.dims[k].nx, nu = qp.dims[k].nu, ng = qp.dims[k].ng;
    K.block(xo[k], xo[k], nx, nx) += qp.Q[k];
    K.block(uo[k], uo[k], nu, nu) += qp.R[k];
    K.block(uo[k], xo[k], nu, nx) += qp.S[k];
    K.block(xo[k], uo[k], nx, nu) += qp.S[k].transpose();
    rhs.segment(xo[k], nx) = -qp.q[k];
    rhs.segment(uo[k], nu) = -qp.r[k];
    // g rows
    K.block(nv + go[k], xo[k], ng, nx) = qp.D[k];
    K.block(nv + go[k], uo[k], ng, nu) = qp.E[k];
    rhs.segment(nv + go[k], ng) = qp.g_lb[k];
  }
  const Index nx0 = qp.dims[0].nx;
  K.block(nv, xo[0], nx0, nx0) = Matrix::Identity(nx0, nx0);
  rhs.segment(nv, nx0) = qp.x0;
  for (std::size_t k = 0; k < N; ++k) {
    const Index nx1 = qp.dims[k + 1].nx;
    K.block(nv + po[k], xo[k], nx1, qp.dims[k].nx) = qp.A[k];
    K.block(nv + po[k], uo[k], nx1, qp.dims[k].nu) = qp.B[k];
    K.block(nv + po[k], xo[k + 1], nx1, nx1) = -Matrix::Identity(nx1, nx1);
    rhs.segment(nv + po[k], nx1) = -qp.b[k];
  }
  // Symmetric KKT: copy the constraint Jacobian into the upper right block.
  K.topRightCorner(nv, nc) = K.bottomLeftCorner(nc, nv).transpose();
  const Vector sol = K.fullPivLu().solve(rhs);
  DirectSolution d;
  for (std::size_t k = 0; k < n_stages; ++k) {
    d.x.push_back(sol.segment(xo[k], qp.dims[k].nx));
    d.u.push_back(sol.segment(uo[k], qp.dims[k].nu));
    d.lam_g.push_back(sol.segment(nv + go[k], qp.dims[k].ng));
    if (k < N) d.pi.push_back(sol.segment(nv + po[k], qp.dims[k + 1].nx));
  }
  return d;
}

// The condensed QP solved by the active-set solver equals the direct KKT solve of the OcpQp
// (states, inputs, dynamics and constraint multipliers) on equality-only problems with
// variable stage dimensions.
TEST(Condensing, MatchesDirectKktOnEqualityOnlyProblems) {
  Rng rng(2024);
  for (int trial = 0; trial < 300; ++trial) {
    const int N = rng.integer(1, 8);
    test::RandomOcp ro = test::random_ocp(rng, N, 4, 3, false, 3);
    const OcpQp& ocp = ro.qp;
    DenseQp dense;
    Condenser condenser(ocp, dense);
    // Multipliers are unique only for linearly independent constraints.
    const bool independent =
        dense.n_ineq() == 0 || Eigen::FullPivLU<Matrix>(dense.C).rank() == dense.n_ineq();
    DenseActiveSetSolver solver(dense);
    ASSERT_EQ(solver.solve(dense), Status::Optimal) << trial;
    OcpQpSolution sol;
    sol.resize(ocp);
    condenser.expand(ocp, solver.solution(), sol);
    const DirectSolution d = direct_kkt(ocp);
    for (int k = 0; k <= N; ++k) {
      const auto j = static_cast<std::size_t>(k);
      EXPECT_LE((sol.x[j] - d.x[j]).lpNorm<Eigen::Infinity>(), 1e-8) << trial << " x" << k;
      if (d.u[j].size()) {
        EXPECT_LE((sol.u[j] - d.u[j]).lpNorm<Eigen::Infinity>(), 1e-8) << trial << " u" << k;
      }
      if (d.lam_g[j].size() && independent) {
        EXPECT_LE((sol.lam_g[j] - d.lam_g[j]).lpNorm<Eigen::Infinity>(), 1e-7) << trial;
      }
      if (k < N && independent) {
        EXPECT_LE((sol.pi[j] - d.pi[j]).lpNorm<Eigen::Infinity>(), 1e-7) << trial << " pi" << k;
      }
    }
    const test::Kkt kkt = test::ocp_kkt_residuals(ocp, sol);
    EXPECT_LE(kkt.worst(), 1e-8) << trial;
  }
}

// With inequalities: condense, solve, expand; the OCP KKT conditions (recomputed from the
// OcpQp data, with the expanded multipliers) hold.
// A stage without states or inputs validates and condenses (it crashed in OcpQp::validate()).
TEST(Condensing, StageWithoutStatesOrInputs) {
  OcpQp qp({StageDims{2, 1, 0}, StageDims{0, 0, 0}, StageDims{2, 0, 0}});
  qp.Q[0].setIdentity();
  qp.R[0].setIdentity();
  qp.Q[2].setIdentity();
  EXPECT_NO_THROW(qp.validate());
  DenseQp dense;
  Condenser condenser(qp, dense);
  EXPECT_EQ(dense.nz(), 1);
  EXPECT_EQ(dense.H(0, 0), 1.0);  // R_0 only: u_0 cannot reach x_2 through an empty x_1
}

TEST(Condensing, ExpandedSolutionSatisfiesOcpKkt) {
  Rng rng(77);
  for (int trial = 0; trial < 500; ++trial) {
    const int N = rng.integer(1, 10);
    test::RandomOcp ro = test::random_ocp(rng, N, 4, 3, true);
    DenseQp dense;
    Condenser condenser(ro.qp, dense);
    DenseActiveSetSolver solver(dense);
    const Status st = solver.solve(dense);
    ASSERT_EQ(st, Status::Optimal) << trial << " " << to_string(st);
    OcpQpSolution sol;
    sol.resize(ro.qp);
    condenser.expand(ro.qp, solver.solution(), sol);
    const test::Kkt kkt = test::ocp_kkt_residuals(ro.qp, sol);
    EXPECT_LE(kkt.stationarity, 1e-8) << trial;
    EXPECT_LE(kkt.primal, 1e-8) << trial;
    EXPECT_LE(kkt.dual_sign, 1e-8) << trial;
    // Complementarity is |λ_i| times the distance to the bound: the solver's contract is the
    // distance (primal tolerance 1e-9, relative), so it is held relative to the largest
    // multiplier (trial 107 of this seed has |λ|∞ = 1.9e5 on a nearly dependent active set).
    const DenseQpSolution& d = solver.solution();
    const double lam_max =
        std::max({1.0, d.lam_c.lpNorm<Eigen::Infinity>(), d.lam_z.lpNorm<Eigen::Infinity>()});
    EXPECT_LE(kkt.complementarity, 1e-8 * lam_max) << trial;
  }
}

// update() refreshes exactly what make_dense() would compute for new per-sample data, and
// does not allocate.
TEST(Condensing, UpdateEqualsFreshCondensingAndDoesNotAllocate) {
  Rng rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    test::RandomOcp ro = test::random_ocp(rng, rng.integer(1, 8), 4, 3, true);
    OcpQp& ocp = ro.qp;
    DenseQp dense;
    Condenser condenser(ocp, dense);
    const OcpQp original = ocp;
    // New per-sample data.
    ocp.x0 = rng.vector(ocp.dims[0].nx);
    for (std::size_t k = 0; k < ocp.dims.size(); ++k) {
      ocp.q[k] = rng.vector(ocp.dims[k].nx);
      ocp.r[k] = rng.vector(ocp.dims[k].nu);
      for (Index i = 0; i < ocp.dims[k].nu; ++i) {
        if (std::isfinite(ocp.u_ub[k](i))) ocp.u_ub[k](i) += 0.1;
      }
      if (k + 1 < ocp.dims.size()) ocp.b[k] = rng.vector(ocp.dims[k + 1].nx);
    }
    {
      trackmpc::test::AllocationCounter counter;
      condenser.update(ocp, dense);
      EXPECT_EQ(counter.count(), 0u);
    }
    DenseQp fresh;
    Condenser other(ocp, fresh);
    EXPECT_LE((dense.g - fresh.g).lpNorm<Eigen::Infinity>(), 1e-12);
    EXPECT_TRUE(dense.c_lb.isApprox(fresh.c_lb) || (dense.c_lb - fresh.c_lb).norm() < 1e-12 ||
                dense.c_lb.cwiseEqual(fresh.c_lb).all());
    EXPECT_EQ(dense.z_ub, fresh.z_ub);
    EXPECT_EQ(dense.H, fresh.H);
    EXPECT_EQ(dense.C, fresh.C);
    for (Index i = 0; i < dense.n_ineq(); ++i) {
      if (std::isfinite(fresh.c_lb(i))) {
        EXPECT_NEAR(dense.c_lb(i), fresh.c_lb(i), 1e-12);
      }
      if (std::isfinite(fresh.c_ub(i))) {
        EXPECT_NEAR(dense.c_ub(i), fresh.c_ub(i), 1e-12);
      }
    }
    // Back to a problem known to be feasible (x0 and b of the constructed trajectory), new q, r.
    ocp.x0 = original.x0;
    ocp.b = original.b;
    ocp.u_ub = original.u_ub;
    condenser.update(ocp, dense);
    DenseActiveSetSolver solver(dense);
    ASSERT_EQ(solver.solve(dense), Status::Optimal);
    OcpQpSolution sol;
    sol.resize(ocp);
    {
      trackmpc::test::AllocationCounter counter;
      condenser.expand(ocp, solver.solution(), sol);
      EXPECT_EQ(counter.count(), 0u);
    }
    EXPECT_LE(test::ocp_kkt_residuals(ocp, sol).worst(), 1e-8) << trial;
  }
}

TEST(Condensing, BadInput) {
  Rng rng(1);
  test::RandomOcp ro = test::random_ocp(rng, 3, 3, 2, true);
  OcpQp bad = ro.qp;
  bad.A[1] = Matrix::Zero(1, 1);
  EXPECT_THROW(Condenser{bad}, DimensionError);
  bad = ro.qp;
  bad.Q[2](0, 0) = std::nan("");
  EXPECT_THROW(Condenser{bad}, InvalidArgument);
  bad = ro.qp;
  bad.u_lb[0](0) = 2.0;
  bad.u_ub[0](0) = 1.0;
  EXPECT_THROW(Condenser{bad}, InvalidArgument);
  bad = ro.qp;
  bad.x0 = Vector::Zero(bad.dims[0].nx + 1);
  EXPECT_THROW(Condenser{bad}, DimensionError);
  // A condensed problem without input weight is not strictly convex: the dense solver says so.
  bad = ro.qp;
  for (auto& R : bad.R) R.setZero();
  for (auto& S : bad.S) S.setZero();
  for (auto& Q : bad.Q) Q.setZero();
  DenseQp dense;
  Condenser condenser(bad, dense);
  EXPECT_THROW(DenseActiveSetSolver{dense}, InvalidArgument);
}

// OcpQp::validate() tests the weights of a stage only when they differ from the previous
// stage's (time-invariant MPC): an indefinite stage is still found and named, whether it is the
// first stage, a later one that differs, or the first of several equal ones.
TEST(Condensing, IndefiniteWeightsAreNamedWhenStagesShareThem) {
  // A time-invariant double integrator, N = 4: every stage k < N has the same Q, S, R.
  std::vector<StageDims> dims(5, StageDims{2, 1, 0});
  dims[4].nu = 0;
  OcpQp same(dims);
  for (std::size_t k = 0; k < dims.size(); ++k) {
    same.Q[k] = Matrix::Identity(2, 2);
    if (k < 4) {
      same.R[k] = Matrix::Identity(1, 1);
      same.A[k] << 1, 1, 0, 1;
      same.B[k] << 0, 1;
    }
  }
  EXPECT_NO_THROW(Condenser{same});
  auto argument_of = [](const OcpQp& qp) {
    try {
      Condenser c(qp);
    } catch (const InvalidArgument& e) {
      return e.argument();
    }
    return std::string("none");
  };
  OcpQp bad = same;
  bad.Q[0](0, 0) = -1.0;  // stage 0 indefinite, stages 1.. unchanged (positive semidefinite)
  EXPECT_EQ(argument_of(bad), "[Q S'; S R][0]");
  bad = same;
  bad.R[2](0, 0) = -1.0;  // differs from stage 1
  EXPECT_EQ(argument_of(bad), "[Q S'; S R][2]");
  bad = same;
  bad.R[1](0, 0) = -1.0;  // stages 1 and 2 equal and indefinite
  bad.R[2] = bad.R[1];
  EXPECT_EQ(argument_of(bad), "[Q S'; S R][1]");
  bad = same;
  bad.Q[3](1, 1) = std::nan("");
  EXPECT_EQ(argument_of(bad), "[Q S'; S R][3]");
}

}  // namespace
}  // namespace trackmpc::qp
