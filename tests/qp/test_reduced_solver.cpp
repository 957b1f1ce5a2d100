#include <gtest/gtest.h>

#include "../../bench/qp_problems.hpp"
#include "qp_test_util.hpp"
#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/reduced_solver.hpp"

namespace trackmpc::qp {
namespace {

// Every closed loop of the shared benchmark files: the solver on the equality-reduced QP and
// the dense active set on the full condensed QP give the same inputs to 1e-8 at every step
// (the plant driven by the full solver), the reduced solution satisfies the KKT conditions of
// the full condensed QP and of the OcpQp (multipliers of the eliminated rows recovered), and
// the tracking problems lose their equality rows: nz − 2n variables.
TEST(ReducedDenseSolver, ClosedLoopsEqualTheFullSolverAndSatisfyKkt) {
  for (const std::string& name : bench::closed_loop_problem_names()) {
    bench::ClosedLoopProblem p =
        bench::load_closed_loop_problem(bench::closed_loop_problem_path(name));
    DenseQp dense;
    Condenser condenser(p.ocp, dense);
    DenseActiveSetSolver full(dense);
    ReducedDenseSolver reduced(dense);
    EXPECT_EQ(reduced.n_eliminated(), p.tracking() ? 2 * p.n : 0) << name;
    EXPECT_EQ(reduced.reduced_qp().nz(), dense.nz() - reduced.n_eliminated()) << name;
    OcpQpSolution sol;
    sol.resize(p.ocp);
    Vector x = p.x_init;
    double worst_du = 0.0;
    for (int k = 0; k < p.steps; ++k) {
      if (p.kicks.count(k)) x += p.kicks.at(k);
      p.set_sample(x, k);
      condenser.update(p.ocp, dense);
      ASSERT_EQ(full.solve(dense), Status::Optimal) << name << " step " << k;
      ASSERT_EQ(reduced.solve(dense), Status::Optimal) << name << " step " << k;
      worst_du =
          std::max(worst_du, (reduced.solution().z - full.solution().z).lpNorm<Eigen::Infinity>());
      const test::Kkt kd = test::kkt_residuals(dense, reduced.solution());
      EXPECT_LE(kd.worst(), 1e-8) << name << " step " << k;
      EXPECT_NEAR(reduced.info().objective, full.info().objective,
                  1e-8 * (1.0 + std::abs(full.info().objective)))
          << name << " step " << k;
      condenser.expand(p.ocp, reduced.solution(), sol);
      const test::Kkt ko = test::ocp_kkt_residuals(p.ocp, sol);
      const double scale = 1.0 + reduced.solution().lam_c.lpNorm<Eigen::Infinity>() +
                           reduced.solution().lam_z.lpNorm<Eigen::Infinity>() +
                           dense.g.lpNorm<Eigen::Infinity>();
      EXPECT_LE(ko.worst(), 1e-8 * scale) << name << " step " << k;
      x = p.A * x + p.B * full.solution().z.head(p.m);
    }
    EXPECT_LE(worst_du, 1e-8) << name;
  }
}

// Random strictly convex QPs with a known solution and explicit equality rows (A_eq) besides
// equal-bounded C rows: the reduced solver finds z* and its multipliers satisfy the KKT
// conditions of the full QP.
TEST(ReducedDenseSolver, RandomQpsWithEqualitiesReachTheKnownSolution) {
  test::Rng rng(17);
  int solved = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Index n = rng.integer(4, 30);
    const Index m_eq = rng.integer(1, static_cast<int>(n / 3));
    const Index m_c = rng.integer(1, static_cast<int>(n));
    test::KnownQp kq = test::random_known_qp(rng, n, m_eq, m_c, 1e3, trial % 3 == 0);
    DenseQp& qp = kq.qp;
    // One inequality row turned into an equality at its value at z*: eliminated as well.
    const Index row = rng.integer(0, static_cast<int>(m_c - 1));
    const double v = qp.C.row(row).dot(kq.z_star);
    const bool active = qp.c_lb(row) == v || qp.c_ub(row) == v;
    if (!active) qp.c_lb(row) = qp.c_ub(row) = v;
    ReducedDenseSolver solver(qp);
    EXPECT_EQ(solver.n_eliminated(), m_eq + (active ? 0 : 1));
    ASSERT_EQ(solver.solve(qp), Status::Optimal) << "trial " << trial;
    EXPECT_LE((solver.solution().z - kq.z_star).lpNorm<Eigen::Infinity>(),
              1e-7 * (1.0 + kq.z_star.lpNorm<Eigen::Infinity>()))
        << "trial " << trial;
    EXPECT_LE(test::kkt_residuals(qp, solver.solution()).worst(), 1e-8) << "trial " << trial;
    ++solved;
  }
  EXPECT_EQ(solved, 60);
}

// The real-time path: hot-started solves of a closed loop allocate nothing.
TEST(ReducedDenseSolver, SolveDoesNotAllocate) {
  bench::ClosedLoopProblem p =
      bench::load_closed_loop_problem(bench::closed_loop_problem_path("di_track_N10"));
  DenseQp dense;
  Condenser condenser(p.ocp, dense);
  ReducedDenseSolver solver(dense);
  Vector x = p.x_init;
  std::size_t allocations = 0;
  for (int k = 0; k < 20; ++k) {
    p.set_sample(x, k);
    condenser.update(p.ocp, dense);
    trackmpc::test::AllocationCounter counter;
    const Status st = solver.solve(dense);
    allocations += counter.count();
    ASSERT_EQ(st, Status::Optimal);
    x = p.A * x + p.B * solver.solution().z.head(p.m);
  }
  EXPECT_EQ(allocations, 0u);
}

// Bad input: dependent equality rows and no variable left are set-up errors naming "qp"; an
// eliminated row whose bounds separate later is InvalidInput, and so are wrong sizes.
TEST(ReducedDenseSolver, RejectsDependentEqualitiesAndChangedEqualityRows) {
  DenseQp qp(3, 2, 1);
  qp.H = Matrix::Identity(3, 3);
  qp.g.setZero();
  qp.A_eq << 1, 1, 0, 2, 2, 0;  // dependent
  qp.b_eq << 1, 2;
  qp.C << 0, 0, 1;
  qp.c_lb << -1;
  qp.c_ub << 1;
  qp.z_lb.setConstant(-kInf);
  qp.z_ub.setConstant(kInf);
  try {
    ReducedDenseSolver s(qp);
    FAIL() << "dependent equality rows accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("rank is 1 of 2"), std::string::npos) << e.what();
  }
  qp.A_eq.row(1) << 0, 1, 0;
  qp.c_lb << 0.5;
  qp.c_ub << 0.5;  // three equality rows, three variables
  EXPECT_THROW(ReducedDenseSolver s(qp), InvalidArgument);
  DenseQp eq(4, 2, 1);
  eq.H = Matrix::Identity(4, 4);
  eq.g << 0, 0, 0, -1;
  eq.A_eq << 1, 1, 0, 0, 0, 1, 0, 0;
  eq.b_eq << 1, 2;
  eq.C << 1, 0, 1, 0;
  eq.c_lb << 0.25;
  eq.c_ub << 0.25;
  eq.z_lb.setConstant(-kInf);
  eq.z_ub.setConstant(kInf);
  eq.z_ub(3) = 0.5;
  ReducedDenseSolver s(eq);
  EXPECT_EQ(s.n_eliminated(), 3);
  ASSERT_EQ(s.solve(eq), Status::Optimal);
  // z0 + z1 = 1, z1 = 2, z0 + z2 = 0.25 and z3 at its bound 0.5 (unconstrained: 1).
  EXPECT_NEAR(s.solution().z(0), -1.0, 1e-12);
  EXPECT_NEAR(s.solution().z(1), 2.0, 1e-12);
  EXPECT_NEAR(s.solution().z(2), 1.25, 1e-12);
  EXPECT_NEAR(s.solution().z(3), 0.5, 1e-12);
  EXPECT_NEAR(s.solution().lam_z(3), 0.5, 1e-12);
  EXPECT_LE(test::kkt_residuals(eq, s.solution()).worst(), 1e-12);
  eq.c_ub << 0.5;
  EXPECT_EQ(s.solve(eq), Status::InvalidInput);
  eq.c_ub << 0.25;
  eq.g.resize(3);
  EXPECT_EQ(s.solve(eq), Status::InvalidInput);
}

}  // namespace
}  // namespace trackmpc::qp
