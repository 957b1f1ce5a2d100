// The QP backends behind the controllers (settings.backend, qp::Backend): the Riccati IPM and
// the combined OcpSolver against the dense active set (the default) through TrackingMpc and
// MpcForTracking — the seed's double integrator in closed loop, seeded random systems (optimal
// costs agree where the QP is feasible, every backend reports infeasibility where it is not,
// decided independently by an LP on the lifted feasible set) and zero allocations per call.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <iostream>
#include <memory>
#include <random>
#include <string>

#include "mpc/mpc_test_systems.hpp"
#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/model/structure.hpp"
#include "trackmpc/mpc.hpp"

using namespace trackmpc;
using namespace trackmpc::mpc;
using test::double_integrator;
using test::random_case;
using test::RandomCase;
using test::seed_constraints;
using test::uniform;
using test::vec;

namespace {

constexpr qp::Backend kBackends[] = {qp::Backend::DenseActiveSet, qp::Backend::RiccatiIpm,
                                     qp::Backend::OcpSolver};
constexpr qp::Backend kOthers[] = {qp::Backend::RiccatiIpm, qp::Backend::OcpSolver};

// Tolerance on u between a backend and the dense active set. The active set's solution is exact
// to rounding (~1e-12); the IPM stops when every row has s·λ <= tol_complementarity = 1e-9, and
// at a weakly active row (λ* = 0 at s* = 0) that leaves up to √(s·λ) of primal error in
// principle, measured below 1e-6 on the benchmark loops (docs/qp_ipm.md, max‖du‖ 6.4e-7).
constexpr double kTolU = 1e-6;
// Relative tolerance on the optimal cost: V* is stationary at the optimum, the u error above
// enters through the active constraints' multipliers only (first order, ~λ·1e-6 ≤ 1e-6·V*).
constexpr double kTolCost = 1e-6;

const Vector kX0 = vec({2.91, -1.83});

TrackingMpc tracking(qp::Backend b, Index N = 3, TerminalKind t = TerminalKind::InvariantSet) {
  TrackingMpcSettings s;
  s.horizon = N;
  s.terminal = t;
  s.backend = b;
  return TrackingMpc(double_integrator(), seed_constraints(), s);
}
MpcForTracking for_tracking(qp::Backend b, OffsetCost offset = OffsetCost::StateQuadratic,
                            TerminalKind t = TerminalKind::InvariantSet, Index N = 3) {
  MpcForTrackingSettings s;
  s.horizon = N;
  s.offset = offset;
  s.terminal = t;
  s.backend = b;
  return MpcForTracking(double_integrator(), seed_constraints(), s);
}

// KKT residuals each backend reports in result.qp (recomputed by the solver at its returned
// point on its own QP: the condensed one for the active set, the OcpQp for the IPM): every
// solver accepts at 1e-9 relative to the data's scale (max(1, ‖Hz‖∞, ‖g‖∞) for the active set,
// ≤ 100 here), so 1e-7 absolute can only fail on a wrong residual or a wrong solution.
constexpr double kTolKkt = 1e-7;

// The seed's loop (plant = model; the mpc layer's tests cannot use sim::ClosedLoop, which lies
// above it), recording u(k), V*(k), the failures and the largest KKT residuals of the solves.
struct SeedRun {
  Matrix u;  // steps x m
  Vector cost;
  Vector x_end;
  int failures = 0;
  double primal = 0.0, dual = 0.0;
};
template <class Controller, class RefAt>
SeedRun run_seed_loop(Controller& ctl, RefAt ref_at, Index steps) {
  const model::LinearModel mdl = double_integrator();
  SeedRun out;
  out.u = Matrix::Zero(steps, mdl.m());
  out.cost = Vector::Zero(steps);
  Vector x = kX0;
  for (Index k = 0; k < steps; ++k) {
    const auto& res = ctl.control(x, ref_at(k));
    if (res.status == Status::Optimal) {
      out.primal = std::max(out.primal, res.qp.primal_residual);
      out.dual = std::max(out.dual, res.qp.dual_residual);
    } else {
      ++out.failures;
    }
    out.u.row(k) = res.u.transpose();
    out.cost(k) = res.cost;
    x = mdl.A() * x + mdl.B() * res.u;
  }
  out.x_end = x;
  return out;
}

double max_rel_gap(const Vector& a, const Vector& b) {
  double g = 0.0;
  for (Index k = 0; k < a.size(); ++k) {
    g = std::max(g, std::abs(a(k) - b(k)) / std::max(1.0, std::abs(b(k))));
  }
  return g;
}

double rel_gap(double a, double b) {
  return std::abs(a - b) / std::max(1.0, std::abs(b));
}

// ---- random systems (test::random_case, mpc_test_systems.hpp) ----
Vector random_in_box(std::mt19937_64& rng, const Constraints& Z, double scale) {
  Vector x(Z.n());
  for (Index i = 0; i < Z.n(); ++i) x(i) = scale * uniform(rng, Z.x_min(i), Z.x_max(i));
  return x;
}
// The output of a random steady state inside 0.9·λZ (an admissible reference).
Vector random_reference(std::mt19937_64& rng, const SteadyStateParametrisation& par,
                        const Constraints& Z) {
  Vector theta(par.n_theta());
  for (Index i = 0; i < theta.size(); ++i) theta(i) = uniform(rng, -1.0, 1.0);
  const Constraints Zs = Z.scaled(0.9 * 0.99);
  const Vector z = par.M_theta() * theta;
  double s = 1e9;
  for (Index i = 0; i < z.size(); ++i) {
    const double hi = i < Z.n() ? Zs.x_max(i) : Zs.u_max(i - Z.n());
    const double lo = i < Z.n() ? Zs.x_min(i) : Zs.u_min(i - Z.n());
    if (z(i) > 0) s = std::min(s, hi / z(i));
    if (z(i) < 0) s = std::min(s, lo / z(i));
  }
  return par.N_theta() * theta * (s * uniform(rng, 0.0, 1.0));
}

}  // namespace

TEST(Backends, NamesRoundTrip) {
  EXPECT_STREQ(qp::to_string(qp::Backend::DenseActiveSet), "dense_active_set");
  EXPECT_STREQ(qp::to_string(qp::Backend::RiccatiIpm), "riccati_ipm");
  EXPECT_STREQ(qp::to_string(qp::Backend::OcpSolver), "ocp_solver");
  for (qp::Backend b : kBackends) {
    qp::Backend parsed = qp::Backend::DenseActiveSet;
    ASSERT_TRUE(qp::from_string(qp::to_string(b), parsed));
    EXPECT_EQ(parsed, b);
  }
  qp::Backend unchanged = qp::Backend::RiccatiIpm;
  EXPECT_FALSE(qp::from_string("ipm", unchanged));
  EXPECT_EQ(unchanged, qp::Backend::RiccatiIpm);
  EXPECT_EQ(TrackingMpcSettings{}.backend, qp::Backend::DenseActiveSet);
  EXPECT_EQ(MpcForTrackingSettings{}.backend, qp::Backend::DenseActiveSet);
  // A value outside the enum is a set-up error naming the field.
  TrackingMpcSettings s;
  s.backend = static_cast<qp::Backend>(7);
  try {
    TrackingMpc bad(double_integrator(), seed_constraints(), s);
    ADD_FAILURE() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("settings.backend"), std::string::npos) << e.what();
  }
}

// The seed's Fig. 1 loop (N = 3, r = −2 from x0, feasible) with every backend: the same inputs
// and costs as the dense default at every step, KKT residuals below kTolKkt; r = 4.5 at x0 is
// infeasible (x0 ∉ X_3(4.5)), and so is the terminal equality at x0: every backend reports
// PrimalInfeasible.
TEST(Backends, SeedTrackingMpcClosedLoop) {
  const Vector r1 = vec({-2.0});
  auto ref = [&](Index) -> const Vector& { return r1; };
  TrackingMpc dense_mpc = tracking(qp::Backend::DenseActiveSet);
  const SeedRun dense = run_seed_loop(dense_mpc, ref, 60);
  ASSERT_EQ(dense.failures, 0);
  EXPECT_LE(std::max(dense.primal, dense.dual), kTolKkt);
  for (qp::Backend b : kOthers) {
    TrackingMpc mpc = tracking(b);
    const SeedRun run = run_seed_loop(mpc, ref, 60);
    EXPECT_EQ(run.failures, 0) << qp::to_string(b);
    const double du = (run.u - dense.u).cwiseAbs().maxCoeff();
    const double dcost = max_rel_gap(run.cost, dense.cost);
    EXPECT_LE(du, kTolU) << qp::to_string(b);
    EXPECT_LE(dcost, kTolCost) << qp::to_string(b);
    EXPECT_LE(run.primal, kTolKkt) << qp::to_string(b);
    EXPECT_LE(run.dual, kTolKkt) << qp::to_string(b);
    std::cout << "[ backends ] TrackingMpc seed loop, " << qp::to_string(b) << ": max|du| = " << du
              << ", max rel. cost gap = " << dcost << ", max KKT residuals " << run.primal << " / "
              << run.dual << " (dense " << dense.primal << " / " << dense.dual << ")\n";
  }
  for (qp::Backend b : kBackends) {
    TrackingMpc probe = tracking(b);
    EXPECT_EQ(probe.control(kX0, vec({4.5})).status, Status::PrimalInfeasible) << qp::to_string(b);
    TrackingMpc eq = tracking(b, 3, TerminalKind::Equality);
    EXPECT_EQ(eq.control(kX0, vec({-2.0})).status, Status::PrimalInfeasible) << qp::to_string(b);
  }
}

// Fig. 2: the MPC for tracking from x0 with r = 4.5 for k <= 30, then −2, for the quadratic
// and the norm offset costs; the terminal-equality variant is infeasible at x0.
TEST(Backends, SeedMpcForTrackingClosedLoop) {
  const Vector r1 = vec({-2.0}), r2 = vec({4.5});
  auto ref = [&](Index k) -> const Vector& { return k <= 30 ? r2 : r1; };
  for (OffsetCost offset : {OffsetCost::StateQuadratic, OffsetCost::OutputQuadratic,
                            OffsetCost::StateOneNorm, OffsetCost::StateInfNorm}) {
    MpcForTracking dense_mft = for_tracking(qp::Backend::DenseActiveSet, offset);
    const SeedRun dense = run_seed_loop(dense_mft, ref, 100);
    ASSERT_EQ(dense.failures, 0) << to_string(offset);
    EXPECT_LE(std::max(dense.primal, dense.dual), kTolKkt) << to_string(offset);
    for (qp::Backend b : kOthers) {
      MpcForTracking mft = for_tracking(b, offset);
      const SeedRun run = run_seed_loop(mft, ref, 100);
      const std::string what = std::string(qp::to_string(b)) + " " + to_string(offset);
      EXPECT_EQ(run.failures, 0) << what;
      const double du = (run.u - dense.u).cwiseAbs().maxCoeff();
      const double dcost = max_rel_gap(run.cost, dense.cost);
      EXPECT_LE(du, kTolU) << what;
      EXPECT_LE(dcost, kTolCost) << what;
      EXPECT_LE(run.primal, kTolKkt) << what;
      EXPECT_LE(run.dual, kTolKkt) << what;
      EXPECT_NEAR(run.x_end(0), -2.0, 1e-4) << what;
      std::cout << "[ backends ] MpcForTracking seed loop, " << what << ": max|du| = " << du
                << ", max rel. cost gap = " << dcost << ", max KKT residuals " << run.primal
                << " / " << run.dual << " (dense " << dense.primal << " / " << dense.dual << ")\n";
    }
  }
  for (qp::Backend b : kBackends) {
    MpcForTracking eq = for_tracking(b, OffsetCost::StateQuadratic, TerminalKind::Equality);
    EXPECT_EQ(eq.control(kX0, vec({4.5})).status, Status::PrimalInfeasible) << qp::to_string(b);
    EXPECT_EQ(eq.control(vec({2.91, -1.40}), vec({4.5})).status, Status::Optimal)
        << qp::to_string(b);
  }
}

// Seeded random stabilisable systems: for random states in (and beyond) the state box and
// random admissible references, x ∈ X_N decided by one LP on the lifted feasible set; where it
// holds every backend is Optimal with the same cost (relative kTolCost) and u (kTolU), where
// it does not every backend reports PrimalInfeasible.
TEST(Backends, RandomSystemsAgree) {
  std::mt19937_64 rng(4711);
  int systems = 0, feasible = 0, infeasible = 0;
  double worst_du = 0.0, worst_cost = 0.0, worst_kkt = 0.0;
  auto compare = [&](auto& ctls, const Vector& x, const Vector& r, bool is_feasible,
                     const std::string& what) {
    const auto& d = ctls[0]->control(x, r);
    const Status want = is_feasible ? Status::Optimal : Status::PrimalInfeasible;
    EXPECT_EQ(d.status, want) << what;
    if (d.status == Status::Optimal) {
      worst_kkt = std::max({worst_kkt, d.qp.primal_residual, d.qp.dual_residual});
    }
    for (std::size_t b = 1; b < ctls.size(); ++b) {
      const auto& res = ctls[b]->control(x, r);
      EXPECT_EQ(res.status, want) << what << " " << qp::to_string(kBackends[b]);
      if (is_feasible && res.status == Status::Optimal && d.status == Status::Optimal) {
        const double du = (res.u_pred - d.u_pred).cwiseAbs().maxCoeff();
        const double dc = rel_gap(res.cost, d.cost);
        worst_du = std::max(worst_du, du);
        worst_cost = std::max(worst_cost, dc);
        EXPECT_LE(dc, kTolCost) << what << " " << qp::to_string(kBackends[b]);
        EXPECT_LE(du, kTolU) << what << " " << qp::to_string(kBackends[b]);
        worst_kkt = std::max({worst_kkt, res.qp.primal_residual, res.qp.dual_residual});
        EXPECT_LE(std::max(res.qp.primal_residual, res.qp.dual_residual), kTolKkt)
            << what << " " << qp::to_string(kBackends[b]);
      }
    }
    (is_feasible ? feasible : infeasible) += 1;
  };
  for (int trial = 0; trial < 30; ++trial) {
    RandomCase c = random_case(rng);
    const Index N = static_cast<Index>(std::uniform_int_distribution<int>(2, 6)(rng));
    std::vector<std::unique_ptr<TrackingMpc>> mpcs;
    std::vector<std::unique_ptr<MpcForTracking>> mfts;
    MpcForTrackingSettings ms;
    ms.horizon = N;
    const OffsetCost offsets[] = {OffsetCost::StateQuadratic, OffsetCost::OutputQuadratic,
                                  OffsetCost::StateOneNorm, OffsetCost::StateInfNorm};
    ms.offset = offsets[trial % 4];
    ms.terminal = trial % 3 == 2 ? TerminalKind::Equality : TerminalKind::InvariantSet;
    TrackingMpcSettings ts;
    ts.horizon = N;
    ts.terminal = trial % 3 == 1 ? TerminalKind::Equality : TerminalKind::InvariantSet;
    try {
      for (qp::Backend b : kBackends) {
        ts.backend = b;
        ms.backend = b;
        mpcs.push_back(std::make_unique<TrackingMpc>(c.model, c.Z, ts));
        mfts.push_back(std::make_unique<MpcForTracking>(c.model, c.Z, ms));
      }
    } catch (const NumericalError&) {
      continue;  // Γ not finitely determined within the cap
    }
    ++systems;
    const SteadyStateParametrisation& par = mfts[0]->parametrisation();
    for (int sample = 0; sample < 12; ++sample) {
      const Vector r = random_reference(rng, par, c.Z);
      const Vector x = random_in_box(rng, c.Z, sample < 6 ? 0.5 : 1.0);
      const std::string what = "trial " + std::to_string(trial) + " sample " +
                               std::to_string(sample) + " N " + std::to_string(N);
      compare(mpcs, x, r, mpcs[0]->is_feasible(x, r),
              what + " TrackingMpc " + to_string(ts.terminal));
      compare(mfts, x, r, mfts[0]->is_feasible(x),
              what + " MpcForTracking " + to_string(ms.offset) + " " + to_string(ms.terminal));
    }
  }
  std::cout << "[ backends ] " << systems << " random systems, " << feasible << " feasible and "
            << infeasible << " infeasible QPs; max|du| = " << worst_du
            << ", max rel. cost gap = " << worst_cost << ", max KKT residual = " << worst_kkt
            << "\n";
  EXPECT_GE(systems, 20);
  EXPECT_GE(feasible, 100);
  EXPECT_GE(infeasible, 50);
}

// The real-time contract on every backend: no heap allocation over 1000 control() calls of
// either controller, including infeasible samples (fallbacks) and a disturbance estimate.
TEST(Backends, ZeroAllocationsPerCall) {
  const model::LinearModel mdl = double_integrator();
  const Vector r1 = vec({-2.0}), r2 = vec({4.5}), d = vec({0.02});
  estimation::DisturbanceModel dist;
  dist.Bd = mdl.B().col(0);
  dist.Dd = Matrix::Zero(1, 1);
  dist.d_max = vec({0.05});
  for (qp::Backend b : kBackends) {
    TrackingMpcSettings ts;
    ts.backend = b;
    TrackingMpc mpc(mdl, seed_constraints(), ts, dist);
    MpcForTrackingSettings ms;
    ms.backend = b;
    MpcForTracking mft(mdl, seed_constraints(), ms, dist);
    ms.offset = OffsetCost::StateOneNorm;
    ms.terminal = TerminalKind::Equality;
    ms.horizon = 10;
    MpcForTracking mft1(mdl, seed_constraints(), ms);
    Vector x1 = kX0, x2 = vec({1.0, 0.0}), x3 = kX0;
    Vector tmp(2);
    int optimal = 0, failed = 0, probe_infeasible = 0;
    auto step = [&](Vector& x, const Vector& u) {
      tmp.noalias() = mdl.A() * x;
      tmp.noalias() += mdl.B() * u;
      x = tmp;
    };
    test::AllocationCounter counter;
    for (int k = 0; k < 1000; ++k) {
      const Vector& r = (k / 40) % 2 == 0 ? r2 : r1;
      const TrackingMpcResult& a = mpc.control(x1, r1, d);
      (a.status == Status::Optimal ? optimal : failed) += 1;
      step(x1, a.u);
      const TrackingMpcResult& f = mpc.control(kX0, r2, d);  // infeasible: fallback
      probe_infeasible += f.status == Status::PrimalInfeasible ? 1 : 0;
      const MpcForTrackingResult& m1 = mft.control(x2, r, d);
      (m1.status == Status::Optimal ? optimal : failed) += 1;
      step(x2, m1.u);
      const MpcForTrackingResult& m2 = mft1.control(x3, r);
      (m2.status == Status::Optimal ? optimal : failed) += 1;
      step(x3, m2.u);
    }
    EXPECT_EQ(counter.count(), 0u) << qp::to_string(b);
    EXPECT_EQ(optimal, 3000) << qp::to_string(b);
    EXPECT_EQ(failed, 0) << qp::to_string(b);
    EXPECT_EQ(probe_infeasible, 1000) << qp::to_string(b);
  }
}
