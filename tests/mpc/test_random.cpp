// Property tests on seeded random stabilisable systems (n <= 4, m <= 2, random boxes):
// Theorem 1 of the seed / theory.md A.5 for the MPC for tracking under random piecewise-constant
// references, the Lyapunov decrease of the tracking MPC (6), and X_N(r) ⊆ X_N^t.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <iostream>
#include <random>

#include "mpc/mpc_test_systems.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/model/structure.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/sets/polyhedron.hpp"

using namespace trackmpc;
using namespace trackmpc::mpc;
using test::random_case;
using test::RandomCase;
using test::uniform;

namespace {

// A feasible initial state for `feasible`: a random point, pulled towards 0 until feasible.
template <class F>
bool random_feasible_state(std::mt19937_64& rng, const Constraints& Z, F feasible, Vector& x) {
  const Index n = Z.n();
  Vector dir(n);
  for (Index i = 0; i < n; ++i) dir(i) = uniform(rng, Z.x_min(i), Z.x_max(i));
  for (double s = 1.0; s > 1e-3; s *= 0.6) {
    x = s * dir;
    if (feasible(x)) return true;
  }
  return false;
}

Vector random_reference(std::mt19937_64& rng, const SteadyStateParametrisation& par,
                        const Constraints& Z) {
  // 80 %: the output of a random admissible steady state (θ scaled into 0.9·λZ); 20 %: that
  // output pushed far out, so that it is not admissible (Theorem 1 (3)).
  Vector theta(par.n_theta());
  for (Index i = 0; i < theta.size(); ++i) theta(i) = uniform(rng, -1.0, 1.0);
  const Constraints Zs = Z.scaled(0.9 * 0.99);
  double s = 1e9;
  const Vector z = par.M_theta() * theta;
  for (Index i = 0; i < Z.n(); ++i) {
    if (z(i) > 0) s = std::min(s, Zs.x_max(i) / z(i));
    if (z(i) < 0) s = std::min(s, Zs.x_min(i) / z(i));
  }
  for (Index i = 0; i < Z.m(); ++i) {
    const double v = z(Z.n() + i);
    if (v > 0) s = std::min(s, Zs.u_max(i) / v);
    if (v < 0) s = std::min(s, Zs.u_min(i) / v);
  }
  Vector r = par.N_theta() * theta * (s * uniform(rng, 0.0, 1.0));
  if (uniform(rng, 0.0, 1.0) < 0.2) r *= 10.0 + 1.0 / std::max(1e-3, r.norm());
  return r;
}

}  // namespace

// Theorem 1: for x(0) ∈ X_N^t and ANY piecewise-constant reference the problem stays feasible,
// the constraints hold, V* decreases by the stage cost while r is constant, and after the last
// switch the state converges to the steady state that minimises V_O (here x_t, the target).
TEST(RandomSystems, Theorem1MpcForTracking) {
  std::mt19937_64 rng(20240611);
  int systems = 0, sequences = 0, steps_total = 0, lyapunov_checks = 0, converged = 0;
  int unreachable_refs = 0;
  for (int trial = 0; trial < 36; ++trial) {
    RandomCase c = random_case(rng);
    MpcForTrackingSettings s;
    s.horizon = static_cast<Index>(std::uniform_int_distribution<int>(2, 5)(rng));
    const OffsetCost offsets[] = {OffsetCost::StateQuadratic, OffsetCost::OutputQuadratic,
                                  OffsetCost::StateOneNorm, OffsetCost::StateInfNorm};
    s.offset = offsets[trial % 4];
    s.terminal = (trial / 4) % 3 == 2 ? TerminalKind::Equality : TerminalKind::InvariantSet;
    std::unique_ptr<MpcForTracking> mft;
    try {
      mft = std::make_unique<MpcForTracking>(c.model, c.Z, s);
    } catch (const NumericalError&) {
      continue;  // Γ not finitely determined within the cap: not a Theorem-1 case
    }
    ++systems;
    const SteadyStateParametrisation& par = mft->parametrisation();
    // The steady state minimising V_O: the target x_t, or for the output cost ℓ_t the direct
    // eq. (5) solution with the same weights (an independent QP).
    TargetSettings ts;
    ts.exact_first = false;
    ts.Q_s = mft->settings().Q_s;
    ts.R_s = mft->settings().R_s;
    SteadyStateTarget lt(c.model, c.Z, ts);
    const Matrix& Q = mft->settings().Q;
    const Matrix& R = mft->settings().R;
    for (int seq = 0; seq < 4; ++seq) {
      Vector x;
      const Vector r0 = random_reference(rng, par, c.Z);
      if (!random_feasible_state(
              rng, c.Z,
              [&](const Vector& v) { return mft->control(v, r0).status == Status::Optimal; }, x)) {
        continue;
      }
      mft->reset();
      ++sequences;
      // 2–4 segments of random lengths; the last one long enough to converge.
      const int segments = std::uniform_int_distribution<int>(2, 4)(rng);
      std::vector<Vector> refs;
      std::vector<int> lengths;
      for (int i = 0; i < segments; ++i) {
        refs.push_back(i == 0 ? r0 : random_reference(rng, par, c.Z));
        lengths.push_back(i + 1 < segments ? std::uniform_int_distribution<int>(1, 15)(rng) : 600);
      }
      double V_prev = 0.0;
      Vector prev_x, prev_u, prev_xs, prev_us;
      for (int i = 0; i < segments; ++i) {
        for (int k = 0; k < lengths[static_cast<std::size_t>(i)]; ++k) {
          const MpcForTrackingResult& res = mft->control(x, refs[static_cast<std::size_t>(i)]);
          ASSERT_EQ(res.status, Status::Optimal)
              << "trial " << trial << " seq " << seq << " segment " << i << " k " << k;
          ASSERT_TRUE(c.Z.contains(x, res.u, 1e-7));
          if (k > 0) {
            const Vector dx = prev_x - prev_xs, du = prev_u - prev_us;
            const double stage = dx.dot(Q * dx) + du.dot(R * du);
            // Tolerance: the QP's primal tolerance (1e-9) times multipliers up to α = 100 of
            // the norm costs' epigraph rows bounds the rounding of V* at about 1e-7.
            ASSERT_LE(res.cost - V_prev, -stage + 1e-7 * std::max(1.0, V_prev))
                << "trial " << trial << " seq " << seq << " segment " << i << " k " << k
                << " excess " << (res.cost - V_prev + stage) << " V " << V_prev << " "
                << to_string(s.offset) << " " << to_string(s.terminal);
            ++lyapunov_checks;
          }
          prev_x = x;
          prev_u = res.u;
          prev_xs = res.x_s;
          prev_us = res.u_s;
          V_prev = res.cost;
          x = c.model.A() * x + c.model.B() * res.u;
          ++steps_total;
        }
      }
      // Convergence to x_t (the admissible target closest to r, Theorem 1 (2)/(3)).
      const MpcForTrackingResult& fin = mft->control(x, refs.back());
      if (!mft->target().solve(refs.back()).admissible) ++unreachable_refs;
      const Vector best = s.offset == OffsetCost::OutputQuadratic
                              ? Vector(lt.solve(refs.back()).x_s)
                              : Vector(fin.x_t);
      const double err = (x - best).cwiseAbs().maxCoeff();
      const double gap = (fin.x_s - best).cwiseAbs().maxCoeff();
      EXPECT_LT(err, 1e-3) << "trial " << trial << " seq " << seq;
      EXPECT_LT(gap, 1e-3) << "trial " << trial << " seq " << seq;
      if (err < 1e-3) ++converged;
    }
  }
  std::cout << "[ Theorem 1 ] " << systems << " random systems, " << sequences
            << " reference sequences (" << unreachable_refs << " ending unreachable), "
            << steps_total << " closed-loop steps, " << lyapunov_checks
            << " Lyapunov decrease checks, " << converged << " converged (offset costs: state "
            << "quadratic, output quadratic, 1-norm, inf-norm; terminal Γ or equality)\n";
  EXPECT_GE(systems, 25);
  EXPECT_GE(sequences, 80);
}

// Eq. (6) with the LQR terminal set: V*(x+) − V*(x) <= −ℓ(x, u) for a constant admissible r,
// and X_N(r) ⊆ X_N^t (Theorem 1 (4)) checked exactly on the lifted polyhedra.
TEST(RandomSystems, TrackingMpcLyapunovAndInclusion) {
  std::mt19937_64 rng(77);
  int systems = 0, runs = 0, checks = 0, inclusions = 0;
  for (int trial = 0; trial < 20; ++trial) {
    RandomCase c = random_case(rng);
    const Index N = static_cast<Index>(std::uniform_int_distribution<int>(2, 4)(rng));
    TrackingMpcSettings ts;
    ts.horizon = N;
    MpcForTrackingSettings ms;
    ms.horizon = N;
    std::unique_ptr<TrackingMpc> mpc;
    std::unique_ptr<MpcForTracking> mft;
    try {
      mpc = std::make_unique<TrackingMpc>(c.model, c.Z, ts);
      mft = std::make_unique<MpcForTracking>(c.model, c.Z, ms);
    } catch (const NumericalError&) {
      continue;
    }
    ++systems;
    const SteadyStateParametrisation& par = mft->parametrisation();
    const Matrix& Q = mpc->settings().Q;
    const Matrix& R = mpc->settings().R;
    const sets::Polyhedron Pt = mft->feasible_set_lifted();
    for (int rep = 0; rep < 3; ++rep) {
      const Vector r = random_reference(rng, par, c.Z);
      Vector x;
      if (!random_feasible_state(
              rng, c.Z,
              [&](const Vector& v) { return mpc->control(v, r).status == Status::Optimal; }, x)) {
        continue;
      }
      mpc->reset();
      ++runs;
      double V_prev = 0.0;
      Vector prev_x, prev_u;
      for (int k = 0; k < 40; ++k) {
        const TrackingMpcResult& res = mpc->control(x, r);
        ASSERT_EQ(res.status, Status::Optimal) << "trial " << trial << " k " << k;
        if (k > 0) {
          const Vector dx = prev_x - res.x_s, du = prev_u - res.u_s;
          ASSERT_LE(res.cost - V_prev,
                    -(dx.dot(Q * dx) + du.dot(R * du)) + 1e-8 * std::max(1.0, V_prev))
              << "trial " << trial << " k " << k;
          ++checks;
        }
        prev_x = x;
        prev_u = res.u;
        V_prev = res.cost;
        x = c.model.A() * x + c.model.B() * res.u;
      }
      // X_N(r) × {θ_r} ⊆ the feasible set of P_N^t (lifted, exact LPs).
      const sets::Polyhedron P1 = mpc->feasible_set_lifted(r);
      const Vector theta = mpc->target().solve(r).theta;
      const Index d1 = P1.dim(), nt = theta.size();
      Matrix M = Matrix::Zero(d1 + nt, d1);
      M.topRows(d1).setIdentity();
      Vector t = Vector::Zero(d1 + nt);
      t.tail(nt) = theta;
      EXPECT_TRUE(P1.is_subset_of(Pt.affine_preimage(M, t), 1e-6)) << "trial " << trial;
      ++inclusions;
    }
  }
  std::cout << "[ Tracking MPC ] " << systems << " random systems, " << runs << " runs, " << checks
            << " Lyapunov decrease checks, " << inclusions << " X_N(r) ⊆ X_N^t inclusions\n";
  EXPECT_GE(systems, 15);
  EXPECT_GE(runs, 30);
}
