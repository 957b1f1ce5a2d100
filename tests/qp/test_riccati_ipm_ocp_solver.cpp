// OcpSolver: the default rule (condensed active set, IPM fallback in the same call), checked by
// KKT residuals recomputed here, against the forced single methods, and for zero allocation.
#include <gtest/gtest.h>

#include "../../bench/qp_problems.hpp"
#include "ipm_test_problems.hpp"
#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/qp/ocp_solver.hpp"

using namespace trackmpc;
using namespace trackmpc::qp;
using namespace trackmpc::qp::ipmtest;

TEST(OcpSolver, RandomProblemsBothMethodsAgree) {
  Rng rng(211);
  RandomOptions o;
  o.p_singular = 0.0;
  for (int c = 0; c < 200; ++c) {
    const OcpQp qp = random_feasible(rng, o);
    OcpSolver def(qp);
    OcpSolverOptions force_ipm;
    force_ipm.force = 2;
    OcpSolver ipm(qp, {}, force_ipm);
    ASSERT_TRUE(def.active_set_enabled());
    ASSERT_EQ(def.solve(qp), Status::Optimal) << "case " << c;
    ASSERT_EQ(ipm.solve(qp), Status::Optimal) << "case " << c;
    EXPECT_EQ(ipm.last_method(), OcpSolver::Method::InteriorPoint);
    const Kkt r = kkt(qp, def.solution());
    double lam = 1.0;
    for (const auto& v : def.solution().pi) lam = std::max(lam, v.lpNorm<Eigen::Infinity>());
    EXPECT_LE(r.max(), 1e-8 * lam) << "case " << c << ": " << r.str();
    for (std::size_t k = 0; k < qp.dims.size(); ++k) {
      EXPECT_LE((def.solution().x[k] - ipm.solution().x[k]).lpNorm<Eigen::Infinity>(), 1e-4)
          << "case " << c;
    }
  }
}

TEST(OcpSolver, FallsBackToIpmWithinTheCall) {
  Rng rng(223);
  RandomOptions o;
  o.p_singular = 0.0;
  o.p_active = 0.8;  // many active constraints: a 1-iteration cap cannot be enough
  int fell_back = 0;
  for (int c = 0; c < 50; ++c) {
    const OcpQp qp = random_feasible(rng, o);
    OcpSolverOptions opt;
    opt.active_set_max_iterations = 1;
    OcpSolver solver(qp, {}, opt);
    ASSERT_EQ(solver.solve(qp), Status::Optimal) << "case " << c;
    EXPECT_LE(kkt(qp, solver.solution()).max(), 1e-8) << "case " << c;
    fell_back += solver.last_method() == OcpSolver::Method::InteriorPoint;
  }
  EXPECT_GT(fell_back, 25);
}

TEST(OcpSolver, SemidefiniteOrLargeProblemsUseIpm) {
  // Zero input weight at one stage with bounds: the condensed Hessian is only semidefinite.
  Rng rng(227);
  RandomOptions o;
  o.p_singular = 0.0;
  OcpQp qp = random_feasible(rng, o);
  qp.R[0].setZero();
  qp.S[0].setZero();
  qp.B[0].col(0).setZero();  // u_0(0) then has no curvature at all in the condensed QP
  qp.E[0].col(0).setZero();
  for (std::size_t k = 0; k < qp.dims.size(); ++k) {  // keep it feasible: drop state/row bounds
    qp.x_lb[k].setConstant(-kInf);
    qp.x_ub[k].setConstant(kInf);
    qp.g_lb[k].setConstant(-kInf);
    qp.g_ub[k].setConstant(kInf);
  }
  qp.u_lb[0].setConstant(-10.0);
  qp.u_ub[0].setConstant(10.0);
  OcpSolver solver(qp);
  EXPECT_FALSE(solver.active_set_enabled());
  ASSERT_EQ(solver.solve(qp), Status::Optimal);
  EXPECT_EQ(solver.last_method(), OcpSolver::Method::InteriorPoint);
  EXPECT_LE(kkt(qp, solver.solution()).max(), 1e-8);

  OcpQp big = random_feasible(rng, o);
  OcpSolverOptions small;
  small.max_condensed_variables = 1;
  OcpSolver solver2(big, {}, small);
  EXPECT_FALSE(solver2.active_set_enabled());
  ASSERT_EQ(solver2.solve(big), Status::Optimal);
}

TEST(OcpSolver, ClosedLoopBenchmarksZeroAllocations) {
  for (const std::string& name :
       {std::string("di_track"), std::string("di_track_N10"), std::string("quad_hover")}) {
    bench::ClosedLoopProblem p =
        bench::load_closed_loop_problem(bench::closed_loop_problem_path(name));
    OcpSolver solver(p.ocp);
    Vector x = p.x_init, xn(p.n);
    int optimal = 0;
    test::AllocationCounter counter;
    for (int k = 0; k < p.steps; ++k) {
      if (p.kicks.count(k)) x += p.kicks.at(k);
      p.set_sample(x, k);
      optimal += solver.solve(p.ocp) == Status::Optimal;
      xn.noalias() = p.A * x;
      xn.noalias() += p.B * solver.solution().u[0].head(p.m);
      x = xn;
    }
    EXPECT_EQ(counter.count(), 0u) << name;
    EXPECT_EQ(optimal, p.steps) << name;
  }
}

TEST(OcpSolver, InfeasibleAndBadInput) {
  Rng rng(229);
  RandomOptions o;
  o.p_singular = 0.0;
  OcpQp qp = random_feasible(rng, o);
  OcpSolver solver(qp);
  ASSERT_EQ(solver.solve(qp), Status::Optimal);
  OcpQp bad = qp;
  bad.x0(0) = std::nan("");
  EXPECT_EQ(solver.solve(bad), Status::InvalidInput);
  // Contradictory bounds on u_0(0) reached through a general row: u_0(0) >= 1 and <= -1.
  std::vector<StageDims> dims = qp.dims;
  dims[0].ng += 1;
  OcpQp inf(dims);
  inf.x0 = qp.x0;
  for (std::size_t k = 0; k < dims.size(); ++k) {
    if (k + 1 < dims.size()) {
      inf.A[k] = qp.A[k];
      inf.B[k] = qp.B[k];
    }
    inf.Q[k] = qp.Q[k];
    inf.R[k] = qp.R[k];
    inf.S[k] = qp.S[k];
  }
  inf.u_lb[0](0) = 1.0;
  inf.E[0](dims[0].ng - 1, 0) = 1.0;
  inf.g_ub[0](dims[0].ng - 1) = -1.0;
  OcpSolver s2(inf);
  EXPECT_EQ(s2.solve(inf), Status::PrimalInfeasible);
  OcpSolverOptions forced;
  forced.force = 2;
  OcpSolver s3(inf, {}, forced);
  EXPECT_EQ(s3.solve(inf), Status::PrimalInfeasible);
  OcpSolverOptions wrong;
  wrong.force = 3;
  EXPECT_THROW(OcpSolver s4(qp, {}, wrong), InvalidArgument);
}
