#include <gtest/gtest.h>

#include "../../bench/qp_problems.hpp"
#include "qp_test_util.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"

namespace trackmpc::qp {
namespace {

// Every closed loop of the benchmark files (README section 1), condensed and solved by the
// hot-started active-set solver: at every step the KKT conditions of the condensed QP and of
// the OcpQp (expanded multipliers) are recomputed here and must hold to 1e-8; the plant stays
// inside the constraints.
TEST(DenseClosedLoop, AllBenchmarkProblemsSatisfyKktAtEveryStep) {
  for (const std::string& name : bench::closed_loop_problem_names()) {
    bench::ClosedLoopProblem p =
        bench::load_closed_loop_problem(bench::closed_loop_problem_path(name));
    DenseQp dense;
    Condenser condenser(p.ocp, dense);
    DenseActiveSetSolver solver(dense);
    OcpQpSolution sol;
    sol.resize(p.ocp);
    Vector x = p.x_init;
    int active_steps = 0;
    for (int k = 0; k < p.steps; ++k) {
      if (p.kicks.count(k)) x += p.kicks.at(k);
      p.set_sample(x, k);
      condenser.update(p.ocp, dense);
      ASSERT_EQ(solver.solve(dense), Status::Optimal) << name << " step " << k;
      const test::Kkt kd = test::kkt_residuals(dense, solver.solution());
      EXPECT_LE(kd.worst(), 1e-8) << name << " step " << k;
      condenser.expand(p.ocp, solver.solution(), sol);
      const test::Kkt ko = test::ocp_kkt_residuals(p.ocp, sol);
      const double scale = 1.0 + solver.solution().lam_c.lpNorm<Eigen::Infinity>() +
                           solver.solution().lam_z.lpNorm<Eigen::Infinity>() +
                           dense.g.lpNorm<Eigen::Infinity>();
      EXPECT_LE(ko.worst(), 1e-8 * scale) << name << " step " << k;
      active_steps += solver.working_set_size() > 0;
      const Vector u = sol.u[0].head(p.m);
      x = p.A * x + p.B * u;
      // Plant = model: the applied state stays in X (bounds on x(1..N) hold at x(1)).
      for (Index i = 0; i < p.n; ++i) {
        EXPECT_LE(x(i), p.ocp.x_ub[1](i) + 1e-8) << name << " step " << k;
        EXPECT_GE(x(i), p.ocp.x_lb[1](i) - 1e-8) << name << " step " << k;
      }
    }
    EXPECT_GT(active_steps, 0) << name;
  }
}

// The MPC for tracking settles at an admissible steady state with output r (theory.md A.5.3):
// for di_track_N10 the final reference −2 is admissible, so y = x_1 → −2 and x⁺ → x. (The
// velocity need not vanish: this system has steady states x_s = (θ1, −½θ2), theory.md B.1, and
// the offset cost penalises C x_s only.)
TEST(DenseClosedLoop, TrackingConvergesToAdmissibleReference) {
  bench::ClosedLoopProblem p =
      bench::load_closed_loop_problem(bench::closed_loop_problem_path("di_track_N10"));
  DenseQp dense;
  Condenser condenser(p.ocp, dense);
  DenseActiveSetSolver solver(dense);
  Vector x = p.x_init, x_prev = x;
  for (int k = 0; k < p.steps; ++k) {
    p.set_sample(x, k);
    condenser.update(p.ocp, dense);
    ASSERT_EQ(solver.solve(dense), Status::Optimal);
    x_prev = x;
    x = p.A * x + p.B * solver.solution().z.head(p.m);
  }
  EXPECT_NEAR(x(0), -2.0, 1e-3);
  EXPECT_LE((x - x_prev).norm(), 1e-3);
}

}  // namespace
}  // namespace trackmpc::qp
