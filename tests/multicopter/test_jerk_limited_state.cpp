// Time-optimal jerk-limited motion between arbitrary states
// (include/trackmpc/multicopter/jerk_limited_state.hpp): limits, targets, optimality against an
// LP on a time grid, blocked intervals, synchronisation, the brake of a start outside the limits,
// the real-time contract, bad input.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support/alloc_counter.hpp"
#include "trackmpc/multicopter/jerk_limited.hpp"
#include "trackmpc/multicopter/jerk_limited_state.hpp"
#include "trackmpc/sets/lp_solver.hpp"

using namespace trackmpc;
using namespace trackmpc::multicopter;

namespace {

// Random limits in [lo, hi] and a state strictly inside them: |a| ≤ a_max, v in [v_min, v_max],
// and the velocity stays inside while the acceleration is brought to zero (sign +1, a start) or
// was brought from zero (sign −1, a target).
struct Generator {
  std::mt19937 rng;
  double lo, hi;
  Generator(unsigned seed, double lo_ = 0.1, double hi_ = 5.0) : rng(seed), lo(lo_), hi(hi_) {}
  double u(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
  StateLimits limits() { return StateLimits{u(lo, hi), -u(lo, hi), u(lo, hi), u(lo, hi)}; }
  KinematicState state(const StateLimits& l, double sign) {
    KinematicState s{u(-5.0, 5.0), 0.0, 0.0};
    for (int tries = 0; tries < 1000; ++tries) {
      s.v = u(l.v_min, l.v_max);
      s.a = u(-l.a_max, l.a_max);
      const double v_end = s.v + sign * s.a * std::abs(s.a) / (2.0 * l.j_max);
      if (v_end <= l.v_max && v_end >= l.v_min) return s;
    }
    return {s.p, 0.0, 0.0};
  }
};

// Samples the profile densely and at every phase boundary (from both sides): limits, continuity
// of p, v, a, and the target to 1e-8. Returns the number of violations (0 expected).
int violations(const JerkProfile& pr, const KinematicState& s0, const KinematicState& sf,
               const StateLimits& l) {
  int bad = 0;
  const double tol_v = 1e-9 * std::max({1.0, l.v_max, -l.v_min});
  const double tol_a = 1e-9 * std::max(1.0, l.a_max);
  auto check = [&](const AxisState& s) {
    bad += s.v > l.v_max + tol_v || s.v < l.v_min - tol_v;
    bad += std::abs(s.a) > l.a_max + tol_a;
    bad += std::abs(s.j) > l.j_max * (1.0 + 1e-12);
  };
  const double T = pr.duration();
  const int n = 400;
  AxisState prev;
  pr.evaluate(0.0, prev);
  bad += prev.p != s0.p || prev.v != s0.v || prev.a != s0.a;
  for (int i = 1; i <= n; ++i) {
    AxisState s;
    pr.evaluate(T * i / n, s);
    check(s);
    const double dt = T / n;
    bad += std::abs(s.p - prev.p) > std::max(l.v_max, -l.v_min) * dt * (1 + 1e-9) + 1e-12;
    bad += std::abs(s.v - prev.v) > l.a_max * dt * (1 + 1e-9) + 1e-12;
    bad += std::abs(s.a - prev.a) > l.j_max * dt * (1 + 1e-9) + 1e-12;
    prev = s;
  }
  for (std::size_t k = 0; k <= 7; ++k) {
    for (double eps : {-1e-12, 0.0, 1e-12}) {
      AxisState s;
      pr.evaluate(pr.t0[k] + eps * (1.0 + T), s);
      check(s);
    }
  }
  AxisState end;
  pr.evaluate(T, end);
  bad += std::abs(end.p - sf.p) > 1e-8 * std::max(1.0, std::abs(sf.p));
  bad += std::abs(end.v - sf.v) > 1e-8 || std::abs(end.a - sf.a) > 1e-8;
  return bad;
}

// Is there a motion from s0 to sf of duration T with the jerk constant on each of N equal
// cells, |j| ≤ j_max, and v, a within the limits at the grid points? An LP (Clp) decides.
// Fixing the jerk to the grid can only cost time and checking v, a only at grid points gains
// at most O(T/N): the LP must be infeasible a few per cent below the minimum duration (and
// inside a wide blocked interval) and feasible a few per cent above it.
bool lp_feasible(const KinematicState& s0, const KinematicState& sf, const StateLimits& l, double T,
                 int N) {
  const double h = T / N;
  Eigen::Matrix3d Phi;
  Phi << 1, h, h * h / 2, 0, 1, h, 0, 0, 1;
  const Vector3 Gam(h * h * h / 6, h * h / 2, h);
  Matrix M = Matrix::Zero(3, N);  // state at grid k = free(k) + M j
  Vector3 free(s0.p, s0.v, s0.a);
  Matrix A_in(4 * N, N);
  Vector b_in(4 * N);
  for (int k = 0; k < N; ++k) {
    M = Phi * M;
    M.col(k) += Gam;
    free = Phi * free;
    A_in.row(4 * k) = M.row(1);
    A_in.row(4 * k + 1) = -M.row(1);
    A_in.row(4 * k + 2) = M.row(2);
    A_in.row(4 * k + 3) = -M.row(2);
    b_in.segment(4 * k, 4) << l.v_max - free(1), free(1) - l.v_min, l.a_max - free(2),
        l.a_max + free(2);
  }
  const Vector3 end = Vector3(sf.p, sf.v, sf.a) - free;
  sets::LpSolver lp;
  const auto r = lp.solve(Vector::Zero(N), A_in, b_in, M, end, Vector::Constant(N, -l.j_max),
                          Vector::Constant(N, l.j_max));
  return r.status == sets::LpStatus::Optimal;
}

}  // namespace

TEST(JerkLimitedState, RandomProfilesRespectLimitsAndReachTheTarget) {
  Generator g(2024);
  int checked = 0, with_block = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const StateLimits l = g.limits();
    const KinematicState s0 = g.state(l, 1.0), sf = g.state(l, -1.0);
    StateAxis ax;
    ASSERT_EQ(ax.plan(s0, sf, l), Status::Ok) << "trial " << trial;
    ASSERT_EQ(violations(ax.profile(), s0, sf, l), 0) << "trial " << trial;
    EXPECT_EQ(ax.duration(), ax.minimum_duration());
    with_block += ax.blocked_count() > 0;
    // Step 2: a longer feasible duration is realised exactly and within the limits.
    double T = ax.minimum_duration() * (1.0 + g.u(0.0, 1.5)) + g.u(0.0, 0.5);
    if (!ax.duration_feasible(T)) T = ax.blocked(0).end * (1.0 + g.u(0.0, 0.5));
    ASSERT_TRUE(ax.duration_feasible(T));
    ASSERT_EQ(ax.plan_duration(T), Status::Ok) << "trial " << trial << " T " << T;
    EXPECT_NEAR(ax.duration(), T, 1e-9 * (1.0 + T));
    ASSERT_EQ(violations(ax.profile(), s0, sf, l), 0) << "trial " << trial << " T " << T;
    ++checked;
  }
  EXPECT_EQ(checked, 3000);
  EXPECT_GT(with_block, 30);  // the instances exercise blocked intervals
}

TEST(JerkLimitedState, RestToRestAgreesWithTheClosedForm) {
  Generator g(7);
  for (int trial = 0; trial < 500; ++trial) {
    const StateLimits l = g.limits();
    const double p0 = g.u(-5, 5), p1 = g.u(-5, 5);
    StateAxis ax;
    ASSERT_EQ(ax.plan({p0, 0, 0}, {p1, 0, 0}, StateLimits{l.v_max, -l.v_max, l.a_max, l.j_max}),
              Status::Ok);
    JerkLimitedAxis closed;
    ASSERT_EQ(closed.plan(p0, p1, JerkLimits{l.v_max, l.a_max, l.j_max}), Status::Ok);
    EXPECT_NEAR(ax.minimum_duration(), closed.minimum_duration(),
                1e-12 * (1.0 + closed.minimum_duration()))
        << "trial " << trial;
    EXPECT_EQ(ax.blocked_count(), 0);
  }
}

TEST(JerkLimitedState, MinimumDurationsAgreeWithAnLpOnATimeGrid) {
  Generator g(99, 0.3, 4.0);
  int tested = 0;
  for (int trial = 0; tested < 300 && trial < 1000; ++trial) {
    const StateLimits l = g.limits();
    const KinematicState s0 = g.state(l, 1.0), sf = g.state(l, -1.0);
    StateAxis ax;
    ASSERT_EQ(ax.plan(s0, sf, l), Status::Ok);
    const double T = ax.minimum_duration();
    if (T < 1e-3) continue;
    // The feasibility claim at 1.03 T needs the durations up to there to be unblocked.
    const bool near_block = ax.blocked_count() > 0 && ax.blocked(0).begin < 1.06 * T;
    SCOPED_TRACE("trial " + std::to_string(trial));
    EXPECT_FALSE(lp_feasible(s0, sf, l, 0.97 * T, 100));
    if (!near_block) {
      EXPECT_TRUE(lp_feasible(s0, sf, l, 1.03 * T, 100));
    }
    ++tested;
  }
  EXPECT_EQ(tested, 300);
}

namespace {

// A start outside the limits: |a| up to 3 a_max and v up to 1.5 times the velocity range beyond
// either limit, redrawn until it is outside (beyond a limit, or the velocity must pass one).
KinematicState outside_state(Generator& g, const StateLimits& l) {
  for (;;) {
    const double w = l.v_max - l.v_min;
    KinematicState s{g.u(-5.0, 5.0), g.u(l.v_min - 1.5 * w, l.v_max + 1.5 * w),
                     g.u(-3.0 * l.a_max, 3.0 * l.a_max)};
    const double v_end = s.v + s.a * std::abs(s.a) / (2.0 * l.j_max);
    if (std::abs(s.a) > l.a_max || s.v > l.v_max || s.v < l.v_min || v_end > l.v_max ||
        v_end < l.v_min)
      return s;
  }
}

// Inside in the sense of the planner: within the limits, and the velocity stays within them
// while the acceleration is brought to zero at full jerk.
bool inside(const KinematicState& s, const StateLimits& l) {
  const double tol = 1e-9 * std::max({1.0, l.v_max, -l.v_min, l.a_max});
  const double v_end = s.v + s.a * std::abs(s.a) / (2.0 * l.j_max);
  return std::abs(s.a) <= l.a_max + tol && s.v <= l.v_max + tol && s.v >= l.v_min - tol &&
         v_end <= l.v_max + tol && v_end >= l.v_min - tol;
}

}  // namespace

TEST(JerkLimitedState, BrakeBringsAStartOutsideTheLimitsInside) {
  Generator g(41);
  int braked = 0, with_hold = 0, entering = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const StateLimits l = g.limits();
    const KinematicState s0 = outside_state(g, l), sf = g.state(l, -1.0);
    StateAxis ax;
    SCOPED_TRACE("trial " + std::to_string(trial));
    ASSERT_EQ(ax.plan(s0, sf, l), Status::Ok);
    const JerkProfile& b = ax.brake();
    const double tb = ax.brake_duration();
    ASSERT_GT(tb, 0.0);
    ++braked;
    with_hold += b.t[1] > 0.0;
    entering += b.t[2] > 0.0;
    // Full jerk, then a hold, then (if the velocity had to pass a limit) the opposite full jerk.
    EXPECT_EQ(std::abs(b.j[0]), l.j_max);
    EXPECT_EQ(b.j[1], 0.0);
    for (std::size_t k = 3; k < 7; ++k) EXPECT_EQ(b.t[k], 0.0);
    EXPECT_TRUE(inside(ax.brake_end(), l));
    EXPECT_EQ(b.p[7], ax.brake_end().p);
    // The motion starts at s0, is continuous at the brake's end, and the part after it is
    // within the limits and reaches the target.
    AxisState at0, before, after, end;
    ax.evaluate(0.0, at0);
    EXPECT_EQ(at0.p, s0.p);
    EXPECT_EQ(at0.v, s0.v);
    EXPECT_EQ(at0.a, s0.a);
    ax.evaluate(tb * (1.0 - 1e-12), before);
    ax.evaluate(tb, after);
    EXPECT_NEAR(before.p, after.p, 1e-9 * (1.0 + std::abs(after.p)));
    EXPECT_NEAR(before.v, after.v, 1e-9 * (1.0 + std::abs(after.v)));
    EXPECT_NEAR(before.a, after.a, 1e-9 * (1.0 + std::abs(after.a)));
    EXPECT_EQ(violations(ax.profile(), ax.brake_end(), sf, l), 0);
    EXPECT_EQ(ax.duration(), tb + ax.profile().duration());
    EXPECT_EQ(ax.minimum_duration(), ax.duration());
    ax.evaluate(ax.duration(), end);
    EXPECT_NEAR(end.p, sf.p, 1e-8 * std::max(1.0, std::abs(sf.p)));
    // Step 2 counts the brake: a longer total duration is realised after the same brake.
    const double T = ax.blocked_count() > 0 ? ax.blocked(ax.blocked_count() - 1).end * 1.1
                                            : ax.minimum_duration() * 1.3 + 0.1;
    ASSERT_EQ(ax.plan_duration(T), Status::Ok);
    EXPECT_NEAR(ax.duration(), T, 1e-9 * (1.0 + T));
    EXPECT_EQ(violations(ax.profile(), ax.brake_end(), sf, l), 0);
  }
  EXPECT_EQ(braked, 3000);
  EXPECT_GT(with_hold, 100);  // the draws exercise the acceleration hold
  EXPECT_GT(entering, 10);    // and the ramp that brings a passing velocity back in
}

TEST(JerkLimitedState, AfterTheBrakeTheDurationIsMinimalOnATimeGrid) {
  Generator g(43, 0.3, 4.0);
  int tested = 0;
  for (int trial = 0; tested < 100 && trial < 1000; ++trial) {
    const StateLimits l = g.limits();
    const KinematicState s0 = outside_state(g, l), sf = g.state(l, -1.0);
    StateAxis ax;
    ASSERT_EQ(ax.plan(s0, sf, l), Status::Ok);
    // The brake ends on the border of the limits, where a full-jerk ramp is forced; 100 grid
    // cells resolve it only if they are short against it: motions over 20 s (a brake far out
    // with a small j_max) are left out.
    const double T = ax.profile().duration();
    if (T < 1e-3 || T > 20.0) continue;
    const bool near_block =
        ax.blocked_count() > 0 && ax.blocked(0).begin - ax.brake_duration() < 1.06 * T;
    SCOPED_TRACE("trial " + std::to_string(trial));
    EXPECT_FALSE(lp_feasible(ax.brake_end(), sf, l, 0.97 * T, 100));
    if (!near_block) {
      EXPECT_TRUE(lp_feasible(ax.brake_end(), sf, l, 1.03 * T, 100));
    }
    ++tested;
  }
  EXPECT_EQ(tested, 100);
}

TEST(JerkLimitedState, SynchronisationWithBrakes) {
  Generator g(47);
  for (int trial = 0; trial < 500; ++trial) {
    std::array<StateLimits, 3> l;
    std::array<KinematicState, 3> s0, sf;
    for (std::size_t k = 0; k < 3; ++k) {
      l[k] = g.limits();
      s0[k] = k == 1 ? g.state(l[k], 1.0) : outside_state(g, l[k]);  // two axes brake
      sf[k] = g.state(l[k], -1.0);
    }
    StateTrajectory traj;
    SCOPED_TRACE("trial " + std::to_string(trial));
    ASSERT_EQ(traj.plan(s0, sf, l, trial % 2 ? Synchronization::Phase : Synchronization::Time),
              Status::Ok);
    EXPECT_FALSE(traj.phase_synchronized());
    const double T = traj.duration();
    for (int k = 0; k < 3; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const StateAxis& ax = traj.axis(k);
      EXPECT_EQ(ax.brake_duration() > 0.0, k != 1);
      EXPECT_LE(ax.minimum_duration(), T * (1 + 1e-12));
      ASSERT_NEAR(ax.duration(), T, 1e-9 * (1 + T));
      EXPECT_EQ(violations(ax.profile(), ax.brake_end(), sf[i], l[i]), 0);
    }
    Vector3 p, v, a, j;
    traj.evaluate(T, p, v, a, j);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(p(k), sf[static_cast<std::size_t>(k)].p, 1e-8 * (1.0 + std::abs(p(k))));
  }
}

namespace {

// The first random axis (seeded) whose blocked interval is wider than 20 % of its start.
bool find_blocked_axis(Generator& g, StateAxis& ax, KinematicState& s0, KinematicState& sf,
                       StateLimits& l) {
  for (int trial = 0; trial < 20000; ++trial) {
    l = g.limits();
    s0 = g.state(l, 1.0);
    sf = g.state(l, -1.0);
    if (ax.plan(s0, sf, l) != Status::Ok) return false;
    if (ax.blocked_count() > 0 && ax.blocked(0).end > 1.2 * ax.blocked(0).begin &&
        ax.blocked(0).begin > 1.1 * ax.minimum_duration())
      return true;
  }
  return false;
}

}  // namespace

TEST(JerkLimitedState, BlockedIntervalsAreInfeasibleAndTheirBordersFeasible) {
  Generator g(3, 0.3, 4.0);
  int found = 0;
  for (int n = 0; n < 5; ++n) {
    StateAxis ax;
    KinematicState s0, sf;
    StateLimits l;
    ASSERT_TRUE(find_blocked_axis(g, ax, s0, sf, l));
    ++found;
    const BlockedInterval b = ax.blocked(0);
    const double mid = (b.begin + b.end) / 2;
    SCOPED_TRACE("blocked (" + std::to_string(b.begin) + ", " + std::to_string(b.end) + ")");
    EXPECT_FALSE(ax.duration_feasible(mid));
    EXPECT_EQ(ax.plan_duration(mid), Status::InvalidInput);
    EXPECT_EQ(ax.verdict(), JerkVerdict::DurationBlocked);
    // The LP agrees: no motion of the middle duration, motions just outside the interval.
    EXPECT_FALSE(lp_feasible(s0, sf, l, mid, 200));
    EXPECT_TRUE(lp_feasible(s0, sf, l, b.end * 1.03, 200));
    const double before = std::max(ax.minimum_duration(), b.begin * 0.97);
    EXPECT_TRUE(lp_feasible(s0, sf, l, before, 200));
    for (double T : {b.begin, b.end, before, b.end * 1.03}) {
      ASSERT_EQ(ax.plan_duration(T), Status::Ok) << T;
      EXPECT_NEAR(ax.duration(), T, 1e-9 * (1 + T));
      EXPECT_EQ(violations(ax.profile(), s0, sf, l), 0) << T;
    }
  }
  EXPECT_EQ(found, 5);
}

TEST(JerkLimitedState, SynchronisationSkipsBlockedIntervals) {
  Generator g(5, 0.3, 4.0);
  StateAxis blocked_axis;
  KinematicState s0, sf;
  StateLimits l;
  ASSERT_TRUE(find_blocked_axis(g, blocked_axis, s0, sf, l));
  const BlockedInterval b = blocked_axis.blocked(0);
  // A second axis whose own minimum lies inside the blocked interval: a rest-to-rest move whose
  // distance is found by bisection on its minimum duration.
  const StateLimits l1{1.0, -1.0, 1.0, 1.0};
  const double target = (b.begin + b.end) / 2;
  double lo = 0.0, hi = 1.0;
  StateAxis probe;
  while (probe.plan({0, 0, 0}, {hi, 0, 0}, l1), probe.minimum_duration() < target) hi *= 2;
  for (int it = 0; it < 80; ++it) {
    const double mid = (lo + hi) / 2;
    probe.plan({0, 0, 0}, {mid, 0, 0}, l1);
    (probe.minimum_duration() < target ? lo : hi) = mid;
  }
  StateTrajectory traj;
  const std::array<KinematicState, 3> start{s0, KinematicState{0, 0, 0}, KinematicState{1, 0, 0}};
  const std::array<KinematicState, 3> goal{sf, KinematicState{lo, 0, 0}, KinematicState{1, 0, 0}};
  ASSERT_EQ(traj.plan(start, goal, {l, l1, l1}), Status::Ok);
  EXPECT_EQ(traj.limiting_axis(), 1);
  EXPECT_TRUE(traj.skipped_blocked_interval());
  EXPECT_EQ(traj.duration(), b.end);  // the end of the blocked interval, not the slowest minimum
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(traj.axis(k).duration(), b.end, 1e-9 * (1 + b.end));
    EXPECT_EQ(violations(traj.axis(k).profile(), start[static_cast<std::size_t>(k)],
                         goal[static_cast<std::size_t>(k)], k == 0 ? l : l1),
              0);
  }
}

TEST(JerkLimitedState, RandomThreeAxisSynchronisation) {
  Generator g(31);
  int skipped = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::array<StateLimits, 3> l;
    std::array<KinematicState, 3> s0, sf;
    for (std::size_t k = 0; k < 3; ++k) {
      l[k] = g.limits();
      s0[k] = g.state(l[k], 1.0);
      sf[k] = g.state(l[k], -1.0);
    }
    StateTrajectory traj;
    ASSERT_EQ(traj.plan(s0, sf, l), Status::Ok) << "trial " << trial;
    skipped += traj.skipped_blocked_interval();
    const double T = traj.duration();
    for (int k = 0; k < 3; ++k) {
      const auto i = static_cast<std::size_t>(k);
      EXPECT_LE(traj.axis(k).minimum_duration(), T * (1 + 1e-12));
      EXPECT_TRUE(traj.axis(k).duration_feasible(T));
      ASSERT_NEAR(traj.axis(k).duration(), T, 1e-9 * (1 + T)) << "trial " << trial;
      ASSERT_EQ(violations(traj.axis(k).profile(), s0[i], sf[i], l[i]), 0) << "trial " << trial;
    }
    // No shorter duration is feasible for all axes: T is the longest minimum or a blocked end.
    bool is_end = false;
    for (int k = 0; k < 3; ++k) {
      for (int b = 0; b < traj.axis(k).blocked_count(); ++b)
        is_end = is_end || traj.axis(k).blocked(b).end == T;
    }
    EXPECT_TRUE(T == traj.axis(traj.limiting_axis()).minimum_duration() || is_end);
  }
  EXPECT_GT(skipped, 20);
}

TEST(JerkLimitedState, PhaseSynchronisationOnCollinearInputs) {
  const StateLimits l{2.0, -2.0, 3.0, 5.0};
  const Vector3 dir(1.0, -0.5, 0.25);
  std::array<KinematicState, 3> s0, sf;
  for (int k = 0; k < 3; ++k) {
    s0[static_cast<std::size_t>(k)] = {0.3 * k, 0.8 * dir(k), -0.4 * dir(k)};
    sf[static_cast<std::size_t>(k)] = {0.3 * k + 3.0 * dir(k), 0.2 * dir(k), 0.1 * dir(k)};
  }
  StateTrajectory traj;
  ASSERT_EQ(traj.plan(s0, sf, l, Synchronization::Phase), Status::Ok);
  EXPECT_TRUE(traj.phase_synchronized());
  EXPECT_EQ(traj.limiting_axis(), 0);
  for (int i = 0; i <= 200; ++i) {  // a straight line: every axis is dir(k) times axis 0
    Vector3 p, v, a, j;
    traj.evaluate(traj.duration() * i / 200.0, p, v, a, j);
    for (int k = 1; k < 3; ++k) {
      EXPECT_NEAR(p(k) - 0.3 * k, dir(k) * p(0), 1e-12);
      EXPECT_NEAR(v(k), dir(k) * v(0), 1e-12);
      EXPECT_NEAR(a(k), dir(k) * a(0), 1e-12);
    }
  }
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>(k);
    EXPECT_EQ(violations(traj.axis(k).profile(), s0[i], sf[i], l), 0);
  }
  // Time synchronisation of the same input lasts as long but is not a straight line in general;
  // a non-collinear input falls back to it.
  StateTrajectory time_sync;
  ASSERT_EQ(time_sync.plan(s0, sf, l), Status::Ok);
  EXPECT_EQ(time_sync.duration(), traj.duration());
  sf[1].v += 0.1;
  ASSERT_EQ(traj.plan(s0, sf, l, Synchronization::Phase), Status::Ok);
  EXPECT_FALSE(traj.phase_synchronized());
}

TEST(JerkLimitedState, PlanAndEvaluateDoNotAllocate) {
  Generator g(8);
  std::vector<std::array<StateLimits, 3>> limits(300);
  std::vector<std::array<KinematicState, 3>> s0(300), sf(300);
  for (std::size_t i = 0; i < limits.size(); ++i) {
    for (std::size_t k = 0; k < 3; ++k) {
      limits[i][k] = g.limits();
      s0[i][k] = g.state(limits[i][k], 1.0);
      sf[i][k] = g.state(limits[i][k], -1.0);
    }
  }
  StateTrajectory traj;
  Vector3 p, v, a, j;
  int ok = 0;
  test::AllocationCounter counter;
  for (std::size_t i = 0; i < limits.size(); ++i) {
    ok += traj.plan(s0[i], sf[i], limits[i],
                    i % 2 ? Synchronization::Phase : Synchronization::Time) == Status::Ok;
    traj.evaluate(0.4 * traj.duration(), p, v, a, j);
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(ok, 300);
}

TEST(JerkLimitedState, VerdictsForBadOrUnreachableInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const StateLimits l{1.0, -1.0, 1.0, 1.0};
  StateAxis ax;
  EXPECT_EQ(ax.plan_duration(1.0), Status::InvalidInput);  // not planned
  EXPECT_EQ(ax.plan({nan, 0, 0}, {1, 0, 0}, l), Status::InvalidInput);
  EXPECT_EQ(ax.verdict(), JerkVerdict::InvalidInput);
  EXPECT_EQ(ax.plan({0, 0, 0}, {1, 0, 0}, StateLimits{1.0, -1.0, -1.0, 1.0}), Status::InvalidInput);
  EXPECT_EQ(ax.verdict(), JerkVerdict::InvalidLimits);
  EXPECT_EQ(ax.plan({0, 0, 0}, {1, 0, 0}, StateLimits{-1.0, -2.0, 1.0, 1.0}), Status::InvalidInput);
  EXPECT_EQ(ax.verdict(), JerkVerdict::InvalidLimits);
  // v = 0.9 with a = 0.5 must pass v_max = 1 while its acceleration is brought to zero, and
  // a = 1.5 is above a_max: both are braked first.
  ASSERT_EQ(ax.plan({0, 0.9, 0.5}, {1, 0, 0}, l), Status::Ok);
  EXPECT_GT(ax.brake_duration(), 0.0);
  ASSERT_EQ(ax.plan({0, -0.5, 1.5}, {1, 0, 0}, l), Status::Ok);
  EXPECT_NEAR(ax.brake_duration(), 0.5, 1e-12);  // a from 1.5 to 1 at j_max = 1
  // Without jerk nothing can be braked.
  EXPECT_EQ(ax.plan({0, 0, 1.5}, {1, 0, 0}, StateLimits{1.0, -1.0, 1.0, 0.0}),
            Status::InvalidInput);
  EXPECT_EQ(ax.verdict(), JerkVerdict::StartOutsideLimits);
  EXPECT_EQ(ax.plan({0, 0, 0}, {1, 0.9, -0.5}, l), Status::InvalidInput);
  EXPECT_EQ(ax.verdict(), JerkVerdict::TargetOutsideLimits);
  EXPECT_FALSE(ax.valid());
  // Zero jerk: only the constant-acceleration motion, whose duration is the only feasible one.
  const StateLimits frozen{1.0, -1.0, 1.0, 0.0};
  EXPECT_EQ(ax.plan({0, 0, 0}, {1, 0, 0}, frozen), Status::PrimalInfeasible);
  EXPECT_EQ(ax.verdict(), JerkVerdict::Unreachable);
  ASSERT_EQ(ax.plan({0, 0.5, 0}, {1, 0.5, 0}, frozen), Status::Ok);
  EXPECT_DOUBLE_EQ(ax.minimum_duration(), 2.0);
  EXPECT_FALSE(ax.duration_feasible(3.0));
  EXPECT_EQ(ax.plan_duration(3.0), Status::InvalidInput);
  EXPECT_EQ(ax.verdict(), JerkVerdict::DurationBlocked);
  // Durations below the minimum and NaN durations.
  ASSERT_EQ(ax.plan({0, 0, 0}, {1, 0, 0}, l), Status::Ok);
  EXPECT_EQ(ax.plan_duration(0.5 * ax.minimum_duration()), Status::InvalidInput);
  EXPECT_EQ(ax.verdict(), JerkVerdict::DurationBlocked);
  EXPECT_EQ(ax.plan_duration(nan), Status::InvalidInput);
  EXPECT_EQ(ax.verdict(), JerkVerdict::InvalidInput);
  // Already at the target: zero duration.
  ASSERT_EQ(ax.plan({1, 0.2, 0.1}, {1, 0.2, 0.1}, l), Status::Ok);
  EXPECT_EQ(ax.minimum_duration(), 0.0);
  // The trajectory reports the failing axis.
  StateTrajectory traj;
  std::array<KinematicState, 3> s0{}, sf{};
  sf[2].v = nan;
  EXPECT_EQ(traj.plan(s0, sf, l), Status::InvalidInput);
  EXPECT_EQ(traj.failed_axis(), 2);
  EXPECT_FALSE(traj.valid());
  Vector3 p, v, a, j;
  EXPECT_EQ(traj.evaluate(0.0, p, v, a, j), Status::InvalidInput);
  EXPECT_STREQ(to_string(JerkVerdict::DurationBlocked),
               "duration infeasible (too short or blocked)");
}

// The two full-state instance files of bench_jerk_limited (bench/data, bench/gen_jerk_states.py
// --seed 1, with and without --outside): every instance is planned, and the sum and the
// index-weighted sum of the 3-DoF durations equal those recorded with the implementation before
// issue 18's speed work (zero-length phases skipped in the residuals, products for /6 and /J)
// to 1e-12 relative (per instance the two agree to 7.2e-16; ruckig's durations agree with them
// to 8.2e-16 inside and 6.0e-14 with brakes, docs/performance.md).
TEST(JerkLimitedState, InstanceFileDurationsUnchanged) {
  struct Case {
    const char* file;
    double sum, weighted;
  };
  const Case cases[] = {
      {"jerk_states_seed1_1000.csv", 2266.2042717757527, 1136608.8040748378},
      {"jerk_states_brake_seed1_1000.csv", 3498.6867344454263, 1766847.6969348171}};
  const StateLimits l{5, -5, 10, 50};
  for (const Case& c : cases) {
    std::ifstream in(std::string(TRACKMPC_SOURCE_DIR) + "/bench/data/" + c.file);
    ASSERT_TRUE(in.good()) << c.file;
    std::string line;
    std::getline(in, line);  // header
    StateTrajectory traj;
    double sum = 0.0, weighted = 0.0;
    int n = 0;
    while (std::getline(in, line)) {
      std::stringstream ss(line);
      std::string cell;
      std::vector<double> v;
      while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
      ASSERT_EQ(v.size(), 19u) << c.file << " line " << n + 2;
      std::array<KinematicState, 3> s0, sf;
      for (int k = 0; k < 3; ++k) {
        s0[k] = {v[1 + k], v[4 + k], v[7 + k]};
        sf[k] = {v[10 + k], v[13 + k], v[16 + k]};
      }
      ASSERT_EQ(traj.plan(s0, sf, l), Status::Ok) << c.file << " instance " << n;
      sum += traj.duration();
      weighted += (n + 1) * traj.duration();
      ++n;
    }
    EXPECT_EQ(n, 1000) << c.file;
    EXPECT_NEAR(sum, c.sum, 1e-12 * c.sum) << c.file;
    EXPECT_NEAR(weighted, c.weighted, 1e-12 * c.weighted) << c.file;
  }
}
