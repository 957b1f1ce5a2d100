// The seed's double-integrator example (theory.md B, test cases G 1, 3–8): target existence,
// the terminal sets, the facts drawn in Fig. 1 and Fig. 2, and the unreachable reference.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "mpc/mpc_test_systems.hpp"
#include "trackmpc/model/riccati.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/sets/invariant.hpp"
#include "trackmpc/sets/polyhedron.hpp"

using namespace trackmpc;
using namespace trackmpc::mpc;
using test::double_integrator;
using test::seed_constraints;
using test::vec;

namespace {

const Vector kX0 = vec({2.91, -1.83});
const double kR1 = -2.0;
const double kR2 = 4.5;

TrackingMpc tracking_mpc(Index N, TerminalKind kind = TerminalKind::InvariantSet) {
  TrackingMpcSettings s;
  s.horizon = N;
  s.terminal = kind;
  return TrackingMpc(double_integrator(), seed_constraints(), s);
}

sets::Polyhedron as_polyhedron(const sets::Polygon& p) {
  return p.to_polyhedron();
}

}  // namespace

// G.1 — theory.md B.1: rank[I−A, −B; C, 0] = 3, dim ker[A−I B] = 2, targets ((r,0),(0,0)).
TEST(DoubleIntegrator, TargetExistenceAndValues) {
  const model::LinearModel mdl = double_integrator();
  SteadyStateTarget target(mdl, seed_constraints());
  const SteadyStateParametrisation& par = target.parametrisation();
  EXPECT_EQ(par.steady_state_rank(), 3);
  EXPECT_EQ(par.n_theta(), 2);
  EXPECT_EQ(par.rank_dynamics(), 2);
  EXPECT_TRUE(par.every_output_reachable());
  // M_θ spans the steady states: [A−I, B] M_θ = 0 and N_θ = C M_x.
  Matrix E(2, 4);
  E << mdl.A() - Matrix::Identity(2, 2), mdl.B();
  EXPECT_LT((E * par.M_theta()).norm(), 1e-12);
  EXPECT_LT((par.N_theta() - mdl.C() * par.M_x()).norm(), 1e-12);
  for (double r : {-4.95, -4.5, -2.0, 0.0, 1.0, 3.3, 4.5, 4.95}) {
    const TargetResult& res = target.solve(vec({r}));
    ASSERT_EQ(res.status, Status::Optimal) << r;
    EXPECT_TRUE(res.admissible) << r;
    EXPECT_NEAR(res.x_s(0), r, 1e-6);
    EXPECT_NEAR(res.x_s(1), 0.0, 1e-6);
    EXPECT_NEAR(res.u_s.cwiseAbs().maxCoeff(), 0.0, 1e-6);
    EXPECT_NEAR(res.y_s(0), r, 1e-6);
  }
  // Beyond λ·5 = 4.95 the closest admissible steady state is returned and flagged.
  for (double r : {5.0, 6.0, -7.0}) {
    const TargetResult& res = target.solve(vec({r}));
    ASSERT_EQ(res.status, Status::Optimal);
    EXPECT_FALSE(res.admissible);
    EXPECT_NEAR(res.x_s(0), std::copysign(4.95, r), 1e-6);
    EXPECT_NEAR(res.x_s(1), 0.0, 1e-6);
    EXPECT_NEAR(res.u_s.cwiseAbs().maxCoeff(), 0.0, 1e-6);
  }
  // The direct eq. (5) (no exact stage) gives the same for this plant (u_s = 0 is optimal).
  TargetSettings ts;
  ts.exact_first = false;
  SteadyStateTarget direct(mdl, seed_constraints(), ts);
  const TargetResult& res = direct.solve(vec({-2.0}));
  ASSERT_EQ(res.status, Status::Optimal);
  EXPECT_NEAR(res.x_s(0), -2.0, 1e-6);
  EXPECT_TRUE(res.admissible);
}

// G.3 — theory.md B.4: X_f(−2) has 4 facets, X_f(4.5) has 5; the slice of Γ used by control()
// equals the set computed directly in error coordinates.
TEST(DoubleIntegrator, StandardTerminalSets) {
  const model::LinearModel mdl = double_integrator();
  const model::LqrResult lq =
      model::lqr(mdl.A(), mdl.B(), Matrix::Identity(2, 2), Matrix::Identity(2, 2));
  TrackingMpc mpc = tracking_mpc(3);
  for (auto [r, facets] : {std::pair<double, Index>{kR1, 4}, {kR2, 5}}) {
    const sets::Polyhedron direct =
        standard_terminal_set(mdl, seed_constraints(), lq.K, vec({r, 0.0}), vec({0.0, 0.0}));
    EXPECT_EQ(direct.num_constraints(), facets) << "r = " << r;
    const sets::Polyhedron slice = mpc.terminal_set(vec({r}));
    EXPECT_EQ(slice.num_constraints(), facets) << "r = " << r;
    EXPECT_TRUE(slice.equals(direct, 1e-7)) << "r = " << r;
    EXPECT_TRUE(direct.contains(vec({r, 0.0})));
  }
}

// G.4 — Fig. 1: x0 ∈ X_3(−2), x0 ∉ X_3(4.5), X_3(−2) ∩ X_3(4.5) = ∅, N = 10 is the smallest
// horizon with x0 ∈ X_N(4.5).
TEST(DoubleIntegrator, Fig1Facts) {
  TrackingMpc mpc3 = tracking_mpc(3);
  EXPECT_TRUE(mpc3.is_feasible(kX0, vec({kR1})));
  EXPECT_FALSE(mpc3.is_feasible(kX0, vec({kR2})));
  const sets::Polygon X3r1 = mpc3.feasible_set(vec({kR1}));
  const sets::Polygon X3r2 = mpc3.feasible_set(vec({kR2}));
  EXPECT_TRUE(X3r1.contains(kX0, 1e-7));
  EXPECT_FALSE(X3r2.contains(kX0, 1e-3));
  EXPECT_TRUE(as_polyhedron(X3r1).intersect(as_polyhedron(X3r2)).is_empty());
  int smallest = -1;
  for (Index N = 1; N <= 12 && smallest < 0; ++N) {
    if (tracking_mpc(N).is_feasible(kX0, vec({kR2}))) smallest = static_cast<int>(N);
  }
  EXPECT_EQ(smallest, 10);
  // x0 lies close to the boundary of X_3(r1) (as drawn): a small step outwards leaves it.
  EXPECT_FALSE(X3r1.contains(kX0 + vec({0.05, 0.0}), 0.0) &&
               X3r1.contains(kX0 + vec({0.0, -0.05}), 0.0));
  // The controller itself agrees with the set computation.
  EXPECT_EQ(mpc3.control(kX0, vec({kR1})).status, Status::Optimal);
  EXPECT_EQ(mpc3.control(kX0, vec({kR2})).status, Status::PrimalInfeasible);
}

// G.5 — terminal equality: x0 ∉ X_3^eq(−2); the MPC for tracking with Γ_eq, N = 3 infeasible.
TEST(DoubleIntegrator, TerminalEqualityInfeasibleAtX0) {
  TrackingMpc eq = tracking_mpc(3, TerminalKind::Equality);
  EXPECT_FALSE(eq.is_feasible(kX0, vec({kR1})));
  const TrackingMpcResult& res = eq.control(kX0, vec({kR1}));
  EXPECT_EQ(res.status, Status::PrimalInfeasible);
  EXPECT_EQ(res.fallback, Fallback::TerminalLaw);
  EXPECT_LE(res.u.cwiseAbs().maxCoeff(), 0.3 + 1e-12);

  MpcForTrackingSettings s;
  s.horizon = 3;
  s.terminal = TerminalKind::Equality;
  MpcForTracking mft(double_integrator(), seed_constraints(), s);
  EXPECT_FALSE(mft.is_feasible(kX0));
  EXPECT_EQ(mft.control(kX0, vec({kR2})).status, Status::PrimalInfeasible);
  // The benchmark's x0 = (2.91, −1.40) is feasible (shared/bench/qp/di_track.json).
  EXPECT_TRUE(mft.is_feasible(vec({2.91, -1.40})));
  EXPECT_EQ(mft.control(vec({2.91, -1.40}), vec({kR2})).status, Status::Optimal);
}

// B.5 last bullet: the N = 3 tracking MPC of Fig. 1 converges to r1 from x0 inside X_3(r1);
// switching to r2 makes it infeasible (reported, fallback applied); the redesigned controller
// (N = 10, X_f(r2)) steers x0 to r2.
TEST(DoubleIntegrator, StandardMpcSwitchAndRedesign) {
  TrackingMpc mpc3 = tracking_mpc(3);
  const sets::Polygon X3r1 = mpc3.feasible_set(vec({kR1}));
  Vector x = kX0;
  double V_prev = INFINITY;
  for (int k = 0; k < 60; ++k) {
    const TrackingMpcResult& res = mpc3.control(x, vec({kR1}));
    ASSERT_EQ(res.status, Status::Optimal) << "k = " << k;
    EXPECT_TRUE(X3r1.contains(x, 1e-6)) << "k = " << k;
    EXPECT_LE(res.cost, V_prev + 1e-9 * std::max(1.0, V_prev));
    V_prev = res.cost;
    x = double_integrator().A() * x + double_integrator().B() * res.u;
    // Switching to r2 at this step makes P_3(x, r2) infeasible.
    if (k == 5 || k == 20) {
      TrackingMpc probe = tracking_mpc(3);
      const TrackingMpcResult& sw = probe.control(x, vec({kR2}));
      EXPECT_EQ(sw.status, Status::PrimalInfeasible);
      EXPECT_EQ(sw.fallback, Fallback::TerminalLaw);
      EXPECT_TRUE(sw.u.allFinite());
    }
  }
  EXPECT_NEAR(x(0), -2.0, 1e-4);
  EXPECT_NEAR(x(1), 0.0, 1e-4);

  // Switch inside one controller: the stored plan is used first, then the terminal law.
  TrackingMpc sw = tracking_mpc(3);
  x = kX0;
  ASSERT_EQ(sw.control(x, vec({kR1})).status, Status::Optimal);
  const Vector planned = sw.result().u_pred.col(1);
  x = double_integrator().A() * x + double_integrator().B() * sw.result().u;
  const TrackingMpcResult& f1 = sw.control(x, vec({kR2}));
  EXPECT_EQ(f1.status, Status::PrimalInfeasible);
  EXPECT_EQ(f1.fallback, Fallback::ShiftedPlan);
  EXPECT_LT((f1.u - planned).norm(), 1e-12);

  // Redesign: N = 10 with X_f(r2).
  RedesignedTrackingMpc redesign(double_integrator(), seed_constraints(), {vec({kR2})}, {10});
  x = kX0;
  for (int k = 0; k < 80; ++k) {
    const TrackingMpcResult& res = redesign.control(x, vec({kR2}));
    ASSERT_EQ(res.status, Status::Optimal) << "k = " << k;
    x = double_integrator().A() * x + double_integrator().B() * res.u;
  }
  EXPECT_NEAR(x(0), 4.5, 1e-4);
  EXPECT_NEAR(x(1), 0.0, 1e-4);
}

// G.6 — Γ is finitely determined for λ = 0.99; X_3^t ⊇ X_3(r1) ∪ X_3(r2); x0 inside X_3^t.
TEST(DoubleIntegrator, InvariantSetForTracking) {
  MpcForTracking mft(double_integrator(), seed_constraints());
  const InvariantSetForTracking& g = mft.invariant_set();
  EXPECT_GE(g.iterations, 1);
  EXPECT_LT(g.iterations, 50);
  EXPECT_GT(g.gamma.num_constraints(), 4);
  std::cout << "[ Gamma ] Gilbert-Tan t* = " << g.iterations << ", " << g.gamma.num_constraints()
            << " irredundant facets\n";
  // Γ is invariant under A_w and lies in W_λ.
  EXPECT_TRUE(sets::is_invariant(g.A_w, g.gamma, 1e-7));
  EXPECT_TRUE(g.gamma.is_subset_of(g.W, 1e-7));
  const sets::Polygon Xt = mft.feasible_set();
  TrackingMpc mpc3 = tracking_mpc(3);
  const sets::Polyhedron Xt_h = as_polyhedron(Xt);
  EXPECT_TRUE(as_polyhedron(mpc3.feasible_set(vec({kR1}))).is_subset_of(Xt_h, 1e-6));
  EXPECT_TRUE(as_polyhedron(mpc3.feasible_set(vec({kR2}))).is_subset_of(Xt_h, 1e-6));
  for (double dx : {-0.05, 0.05}) {  // well inside
    for (double dy : {-0.05, 0.05}) EXPECT_TRUE(Xt.contains(kX0 + vec({dx, dy}), 0.0));
  }
  EXPECT_TRUE(mft.is_feasible(kX0));
  // Proj_x Z_s is the rectangle [−4.95, 4.95] × [−0.1485, 0.1485] (theory.md B.1).
  const sets::Polygon Zs = mft.steady_state_projection();
  EXPECT_EQ(Zs.num_vertices(), 4);
  EXPECT_NEAR(Zs.vertices().row(0).maxCoeff(), 4.95, 1e-7);
  EXPECT_NEAR(Zs.vertices().row(1).maxCoeff(), 0.1485, 1e-7);
  EXPECT_NEAR(Zs.area(), 9.9 * 0.297, 1e-6);
  // Proj_x Γ contains Proj_x Z_s (every admissible steady state is in Γ with its own θ).
  EXPECT_TRUE(as_polyhedron(Zs).is_subset_of(as_polyhedron(mft.terminal_projection()), 1e-7));
}

// G.7 — Fig. 2: feasible at every step across the switch, constraints held, final state
// (−2, 0), V* decreasing by at least the stage cost while r is constant, r^a(0) < 0.
TEST(DoubleIntegrator, Fig2ClosedLoop) {
  for (OffsetCost offset : {OffsetCost::StateQuadratic, OffsetCost::OutputQuadratic}) {
    MpcForTrackingSettings s;
    s.offset = offset;
    MpcForTracking mft(double_integrator(), seed_constraints(), s);
    const int steps = 100;
    std::vector<Vector> xs, us;
    Vector x = kX0;
    const model::LinearModel mdl = double_integrator();
    double V_prev = 0.0;
    int checked = 0;
    Vector prev_xs, prev_us;
    for (int k = 0; k < steps; ++k) {
      const Vector r = vec({k <= 30 ? kR2 : kR1});
      const MpcForTrackingResult& res = mft.control(x, r);
      ASSERT_EQ(res.status, Status::Optimal) << to_string(offset) << " k = " << k;
      ASSERT_EQ(res.fallback, Fallback::None);
      EXPECT_LE(x.cwiseAbs().maxCoeff(), 5.0 + 1e-9);
      EXPECT_LE(res.u.cwiseAbs().maxCoeff(), 0.3 + 1e-9);
      if (k == 0) {
        EXPECT_LT(res.y_s(0), 0.0) << to_string(offset);
      }
      if (k > 0 && k != 31) {
        // V*(x+) − V*(x) <= −‖x − x_s‖²_Q − ‖u − u_s‖²_R of the previous step.
        const Vector dx = xs.back() - prev_xs, du = us.back() - prev_us;
        const double decrease = dx.squaredNorm() + du.squaredNorm();
        EXPECT_LE(res.cost - V_prev, -decrease + 1e-9 * std::max(1.0, V_prev))
            << to_string(offset) << " k = " << k;
        ++checked;
      }
      xs.push_back(x);
      us.push_back(res.u);
      prev_xs = res.x_s;
      prev_us = res.u_s;
      V_prev = res.cost;
      x = mdl.A() * x + mdl.B() * res.u;
    }
    EXPECT_NEAR(x(0), -2.0, 1e-4) << to_string(offset);
    EXPECT_NEAR(x(1), 0.0, 1e-4) << to_string(offset);
    EXPECT_GT(checked, 90);
  }
}

// G.8 — unreachable r = 6: y → the closest admissible output λ·5 = 4.95.
TEST(DoubleIntegrator, UnreachableReference) {
  for (OffsetCost offset : {OffsetCost::StateQuadratic, OffsetCost::OutputQuadratic}) {
    MpcForTrackingSettings s;
    s.offset = offset;
    MpcForTracking mft(double_integrator(), seed_constraints(), s);
    Vector x = vec({0.0, 0.0});
    for (int k = 0; k < 120; ++k) {
      const MpcForTrackingResult& res = mft.control(x, vec({6.0}));
      ASSERT_EQ(res.status, Status::Optimal);
      x = double_integrator().A() * x + double_integrator().B() * res.u;
    }
    EXPECT_NEAR(x(0), 4.95, 1e-4) << to_string(offset);
    EXPECT_NEAR(x(1), 0.0, 1e-4);
    EXPECT_NEAR(mft.result().y_s(0), 4.95, 1e-4);
  }
}
