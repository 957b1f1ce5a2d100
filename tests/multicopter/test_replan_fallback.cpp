// The replanner's own fallback (keep the last feasible primitive, or an emergency stop), the
// tail of a primitive it relies on, the one replanning loop, and their real-time contract.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/multicopter.hpp"

using namespace trackmpc;
using namespace trackmpc::multicopter;

namespace {

Vector3 uniform3(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return Vector3(u(rng), u(rng), u(rng));
}

// Columns c, c+1, c+2 of row k (p at 1, v at 4, a at 7, j at 10).
Vector3 row3(const Matrix& S, Index k, Index c) {
  return S.block<1, 3>(k, c).transpose();
}

Vehicle test_vehicle() {
  Vehicle v;  // f in [5, 30] m/s²
  v.omega_max = 10.0;
  v.v_max = 4.0;
  return v;
}

// A floor and an obstacle around B: every candidate towards B ends inside it.
const Vector3 kGoalA(2.0, 0.0, 1.0), kGoalB(5.0, 0.0, 1.0);
Environment blocked_environment() {
  Environment env;
  env.half_spaces.push_back(floor_plane(0.0));
  env.obstacles.push_back(Box{Vector3(4.5, -0.5, 0.0), Vector3(5.5, 0.5, 2.0)});
  return env;
}

ReplannerSettings test_settings(ReplanFallback fallback) {
  ReplannerSettings s;
  s.min_duration = 0.5;  // durations 0.5, 0.75, ..., 3.0: whole periods of 0.05 s
  s.max_duration = 3.0;
  s.num_durations = 11;
  s.duration_weight = 5.0;
  s.fallback = fallback;
  return s;
}

// Goal A (arrive moving sideways at 1 m/s, so that the kept plan does not end at rest) until
// t_switch, then B inside the obstacle.
constexpr double kSwitch = 0.5;
Goal goal_at(double t) {
  return t < kSwitch - 1e-12 ? Goal::point(kGoalA, Vector3(0, 1, 0)) : Goal::point(kGoalB);
}

// Every flown sample within the limits, above the floor, outside the obstacle, and the flown
// path continuous (no jump from one primitive to the next).
void expect_flown_samples_feasible(const Matrix& S, const Vehicle& v, const Environment& env,
                                   double sample_time) {
  for (Index k = 0; k < S.rows(); ++k) {
    ASSERT_TRUE(S.row(k).head(14).allFinite()) << "row " << k;
    ASSERT_LE(S(k, 13), v.f_max * (1 + 1e-9)) << "row " << k;
    ASSERT_GE(S(k, 13), v.f_min * (1 - 1e-9)) << "row " << k;
    ASSERT_LE(S(k, 14), v.omega_max * (1 + 1e-6)) << "row " << k;
    ASSERT_LE(row3(S, k, 4).norm(), v.v_max * (1 + 1e-6)) << "row " << k;
    const Vector3 p = row3(S, k, 1);
    for (const auto& h : env.half_spaces) ASSERT_GT(h.normal.dot(p - h.point), 0.0);
    for (const auto& b : env.obstacles) ASSERT_FALSE(b.contains(p)) << "row " << k;
    if (k > 0) {
      ASSERT_LE((row3(S, k, 1) - row3(S, k - 1, 1)).norm(),
                v.v_max * sample_time * (1 + 1e-6) + 1e-12)
          << "row " << k;
      ASSERT_LE((row3(S, k, 4) - row3(S, k - 1, 4)).norm(), (v.f_max + 9.81) * sample_time + 1e-9)
          << "row " << k;
    }
  }
}

}  // namespace

TEST(MotionPrimitiveTail, IsTheRestOfThePrimitive) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    MotionPrimitive p;
    const double T = 0.3 + 3 * u(rng);
    EndState end = EndState::full(uniform3(rng, -3, 3), uniform3(rng, -2, 2), uniform3(rng, -2, 2));
    end.fixed = {std::uint8_t(trial % 8), std::uint8_t((trial / 8) % 8), fix::all};
    ASSERT_EQ(p.generate(uniform3(rng, -1, 1), uniform3(rng, -2, 2), uniform3(rng, -3, 3), end, T),
              Status::Ok);
    const double t0 = T * u(rng) * 0.999;
    MotionPrimitive q;
    ASSERT_EQ(p.tail(t0, q), Status::Ok);
    ASSERT_TRUE(q.valid());
    EXPECT_NEAR(q.duration(), T - t0, 1e-15);
    for (int i = 0; i <= 20; ++i) {
      const double t = q.duration() * i / 20;
      EXPECT_LT((q.position(t) - p.position(t0 + t)).norm(), 1e-9);
      EXPECT_LT((q.velocity(t) - p.velocity(t0 + t)).norm(), 1e-9);
      EXPECT_LT((q.acceleration(t) - p.acceleration(t0 + t)).norm(), 1e-9);
      EXPECT_LT((q.jerk(t) - p.jerk(t0 + t)).norm(), 1e-8);
      EXPECT_LT((q.snap(t) - p.snap(t0 + t)).norm(), 1e-8);
    }
    // J of the tail by composite Simpson quadrature of ‖j‖² over [t0, T].
    const int n = 2000;
    const double h = (T - t0) / n;
    double integral = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      integral += w * p.jerk(t0 + i * h).squaredNorm();
    }
    integral *= h / 3;
    const double J = integral / (T - t0);
    EXPECT_NEAR(q.cost(), J, 1e-7 * (1 + J));
  }
  MotionPrimitive p, q;
  EXPECT_EQ(p.tail(0.0, q), Status::InvalidInput);  // invalid primitive
  ASSERT_EQ(p.generate(Vector3::Zero(), Vector3::Zero(), Vector3::Zero(),
                       EndState::full(Vector3::Ones(), Vector3::Zero(), Vector3::Zero()), 2.0),
            Status::Ok);
  ASSERT_EQ(p.tail(0.0, q), Status::Ok);
  EXPECT_EQ(q.cost(), p.cost());
  EXPECT_EQ(p.tail(2.0, q), Status::InvalidInput);
  EXPECT_FALSE(q.valid());
  EXPECT_EQ(p.tail(-1e-3, q), Status::InvalidInput);
  EXPECT_EQ(p.tail(std::numeric_limits<double>::quiet_NaN(), q), Status::InvalidInput);
}

// An obstacle makes every candidate infeasible mid-flight: the flown trajectory stays on the
// last feasible primitive, then stops; the velocity reaches zero and the limits hold.
TEST(ReplanFallback, KeepsLastFeasibleThenStops) {
  const Vehicle vehicle = test_vehicle();
  const Environment env = blocked_environment();
  Replanner planner(vehicle, env, test_settings(ReplanFallback::KeepLastFeasible));
  ReplanningLoopSettings ls;
  ls.period = 0.05;
  ls.duration = 8.0;
  ls.sample_time = 0.01;
  ReplanningLoop loop(planner, Vector3(0, 0, 1), Vector3::Zero(), Vector3::Zero(), ls);
  MotionPrimitive kept, stop;
  double kept_at = -1, stop_at = -1;
  int n_fresh = 0, n_kept = 0, n_stop_new = 0, n_stop_continued = 0;
  const Index per = loop.samples_per_period();
  for (double t = 0; loop.step(goal_at(t)) == Status::Working; t = loop.time()) {
    const ReplannerResult& r = loop.result();
    ASSERT_TRUE(r.flyable) << "t = " << t;
    if (t < kSwitch - 1e-12) {
      ASSERT_EQ(r.status, Status::Ok) << "t = " << t;
      ASSERT_EQ(r.fallback, ReplanFallbackUsed::None);
      kept = r.primitive;
      kept_at = t;
      ++n_fresh;
      continue;
    }
    ASSERT_EQ(r.status, Status::PrimalInfeasible) << "t = " << t;
    EXPECT_EQ(r.candidates_feasible, 0);
    EXPECT_GT(r.rejected_position, 0);
    const Index row0 = (loop.steps_done() - 1) * per;
    if (r.fallback == ReplanFallbackUsed::LastFeasible) {
      ASSERT_EQ(n_stop_new, 0) << "no return to the old plan after a stop";
      EXPECT_NEAR(r.plan_age, t - kept_at, 1e-12);
      ++n_kept;
      // The flown samples are the kept primitive at the time since it was planned.
      for (Index i = 0; i < per; ++i) {
        const double tau = std::min(kept.duration(), t - kept_at + i * ls.sample_time);
        ASSERT_LT((row3(loop.samples(), row0 + i, 1) - kept.position(tau)).norm(), 1e-9);
        ASSERT_LT((row3(loop.samples(), row0 + i, 4) - kept.velocity(tau)).norm(), 1e-9);
      }
      continue;
    }
    ASSERT_EQ(r.fallback, ReplanFallbackUsed::EmergencyStop);
    if (r.plan_age == 0.0) {
      ++n_stop_new;
      stop = r.primitive;
      stop_at = t;
      // The first stop starts where the kept plan ended: at its end, at its end velocity.
      if (n_stop_new == 1) {
        EXPECT_LT((r.primitive.initial_position() - kept.position(kept.duration())).norm(), 1e-9);
        EXPECT_LT((r.primitive.initial_velocity() - kept.velocity(kept.duration())).norm(), 1e-9);
        EXPECT_GT(r.primitive.initial_velocity().norm(), 0.5);  // A is passed at 1 m/s
      }
    } else {
      ++n_stop_continued;
      EXPECT_NEAR(r.plan_age, t - stop_at, 1e-12);
      for (Index i = 0; i < per; ++i) {
        const double tau = std::min(stop.duration(), t - stop_at + i * ls.sample_time);
        ASSERT_LT((row3(loop.samples(), row0 + i, 1) - stop.position(tau)).norm(), 1e-9);
      }
    }
    const double T = r.primitive.duration();
    EXPECT_LT(r.primitive.velocity(T).norm(), 1e-9);
    EXPECT_LT(r.primitive.acceleration(T).norm(), 1e-9);
  }
  EXPECT_EQ(n_fresh, 10);
  EXPECT_GT(n_kept, 5);
  EXPECT_GE(n_stop_new, 1);
  EXPECT_GT(n_stop_continued, 5);
  EXPECT_EQ(loop.fresh_plans(), n_fresh);
  EXPECT_EQ(loop.kept_last_feasible(), n_kept);
  EXPECT_EQ(loop.emergency_stops(), n_stop_new + n_stop_continued);
  EXPECT_EQ(loop.not_flyable(), 0);
  // At rest, hovering, where the stop ended; never near B.
  EXPECT_LT(loop.velocity().norm(), 1e-9);
  EXPECT_LT(loop.acceleration().norm(), 1e-9);
  EXPECT_GT((loop.position() - kGoalB).norm(), 1.0);
  expect_flown_samples_feasible(loop.samples(), vehicle, env, ls.sample_time);
}

TEST(ReplanFallback, EmergencyStopPolicyStopsAtOnce) {
  const Vehicle vehicle = test_vehicle();
  const Environment env = blocked_environment();
  Replanner planner(vehicle, env, test_settings(ReplanFallback::EmergencyStop));
  ReplanningLoopSettings ls;
  ls.period = 0.05;
  ls.duration = 5.0;
  ls.sample_time = 0.01;
  ReplanningLoop loop(planner, Vector3(0, 0, 1), Vector3::Zero(), Vector3::Zero(), ls);
  MotionPrimitive stop;
  double stop_at = -1;
  for (double t = 0; loop.step(goal_at(t)) == Status::Working; t = loop.time()) {
    const ReplannerResult& r = loop.result();
    if (t < kSwitch - 1e-12) continue;
    ASSERT_EQ(r.fallback, ReplanFallbackUsed::EmergencyStop) << "t = " << t;
    ASSERT_TRUE(r.flyable);
    if (stop_at < 0) {
      EXPECT_EQ(r.plan_age, 0.0);  // planned from the state reached at the switch
      stop = r.primitive;
      stop_at = t;
      EXPECT_GT(stop.initial_velocity().norm(), 0.1);
    } else if (t - stop_at < stop.duration() - 1e-9) {
      EXPECT_NEAR(r.plan_age, t - stop_at, 1e-12);  // the stop under way is continued
    }
  }
  EXPECT_EQ(loop.kept_last_feasible(), 0);
  EXPECT_EQ(loop.fresh_plans(), 10);
  EXPECT_LE(stop_at + stop.duration(), ls.duration);
  EXPECT_LT(loop.velocity().norm(), 1e-9);
  expect_flown_samples_feasible(loop.samples(), vehicle, env, ls.sample_time);
}

TEST(ReplanFallback, EdgeCases) {
  const Vehicle vehicle = test_vehicle();
  const Environment env = blocked_environment();
  Replanner planner(vehicle, env, test_settings(ReplanFallback::KeepLastFeasible));
  ReplannerResult r;
  const Vector3 p0(0, 0, 1), zero = Vector3::Zero();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Nothing remembered: an infeasible goal gives an emergency stop from the state.
  EXPECT_EQ(planner.plan(p0, Vector3(1, 0, 0), zero, Goal::point(kGoalB), 0.0, r),
            Status::PrimalInfeasible);
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::EmergencyStop);
  EXPECT_TRUE(r.flyable);
  EXPECT_EQ(r.plan_age, 0.0);
  EXPECT_TRUE(r.primitive.initial_position().isApprox(p0));
  EXPECT_LT(r.primitive.velocity(r.primitive.duration()).norm(), 1e-9);
  EXPECT_TRUE(planner.has_kept());  // the stop is remembered and continued
  EXPECT_EQ(planner.plan(p0, zero, zero, Goal::point(kGoalB), 0.2, r), Status::PrimalInfeasible);
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::EmergencyStop);
  EXPECT_DOUBLE_EQ(r.plan_age, 0.2);

  // A fresh plan, then a NaN state: the plan is continued (it needs no state).
  ASSERT_EQ(planner.plan(p0, zero, zero, Goal::point(kGoalA), 1.0, r), Status::Ok);
  const MotionPrimitive fresh = r.primitive;
  EXPECT_EQ(planner.plan(Vector3(nan, 0, 0), zero, zero, Goal::point(kGoalA), 1.25, r),
            Status::InvalidInput);
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::LastFeasible);
  EXPECT_TRUE(r.flyable);
  EXPECT_DOUBLE_EQ(r.plan_age, 0.25);
  EXPECT_LT((r.primitive.initial_position() - fresh.position(0.25)).norm(), 1e-12);
  EXPECT_NEAR(r.primitive.duration(), fresh.duration() - 0.25, 1e-12);
  // A malformed goal with a finite state: the same fallback, status InvalidInput.
  EXPECT_EQ(planner.plan(p0, zero, zero, Goal::region_at_rest(Box{Vector3::Ones(), zero}), 1.5, r),
            Status::InvalidInput);
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::LastFeasible);
  // The clock running backwards: the kept plan is not used, a stop is made.
  EXPECT_EQ(planner.plan(p0, Vector3(1, 0, 0), zero, Goal::point(kGoalB), 0.5, r),
            Status::PrimalInfeasible);
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::EmergencyStop);
  EXPECT_EQ(r.plan_age, 0.0);
  // A NaN time: InvalidInput and a stop that is not remembered.
  EXPECT_EQ(planner.plan(p0, zero, zero, Goal::point(kGoalA), nan, r), Status::InvalidInput);
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::EmergencyStop);
  EXPECT_TRUE(r.flyable);
  EXPECT_FALSE(planner.has_kept());
  // A NaN state and nothing remembered: nothing to fly.
  EXPECT_EQ(planner.plan(Vector3(nan, 0, 0), zero, zero, Goal::point(kGoalA), 3.0, r),
            Status::InvalidInput);
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::EmergencyStop);
  EXPECT_FALSE(r.flyable);
  EXPECT_FALSE(r.primitive.valid());
  // Falling at 6 m/s 0.3 m above the floor: no stop avoids it (it needs ~0.9 m at 20 m/s²).
  EXPECT_EQ(planner.plan(Vector3(0, 0, 0.3), Vector3(0, 0, -6), zero, Goal::point(kGoalA), 4.0, r),
            Status::PrimalInfeasible);
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::EmergencyStop);
  EXPECT_FALSE(r.flyable);
  EXPECT_TRUE(r.primitive.valid());  // the cheapest stop, for lack of anything better
  EXPECT_LT(r.primitive.velocity(r.primitive.duration()).norm(), 1e-9);
  EXPECT_FALSE(planner.has_kept());
  // reset() forgets a fresh plan.
  ASSERT_EQ(planner.plan(p0, zero, zero, Goal::point(kGoalA), 5.0, r), Status::Ok);
  planner.reset();
  EXPECT_EQ(planner.plan(p0, zero, zero, Goal::point(kGoalB), 5.1, r), Status::PrimalInfeasible);
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::EmergencyStop);
  EXPECT_EQ(r.plan_age, 0.0);

  // EmergencyStop policy: a fresh plan is not continued.
  Replanner stopper(vehicle, env, test_settings(ReplanFallback::EmergencyStop));
  ASSERT_EQ(stopper.plan(p0, zero, zero, Goal::point(kGoalA), 0.0, r), Status::Ok);
  EXPECT_EQ(stopper.plan(p0, Vector3(1, 0, 0), zero, Goal::point(kGoalB), 0.1, r),
            Status::PrimalInfeasible);
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::EmergencyStop);
  EXPECT_EQ(r.plan_age, 0.0);

  ReplannerSettings bad = test_settings(ReplanFallback::KeepLastFeasible);
  bad.fallback = static_cast<ReplanFallback>(7);
  try {
    Replanner p(vehicle, env, bad);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "ReplannerSettings.fallback");
  }
  EXPECT_STREQ(to_string(ReplanFallback::KeepLastFeasible), "keep last feasible");
  EXPECT_STREQ(to_string(ReplanFallbackUsed::LastFeasible), "last feasible");
  EXPECT_STREQ(to_string(ReplanFallbackUsed::EmergencyStop), "emergency stop");
  EXPECT_STREQ(to_string(Status::Working), "working");
}

TEST(ReplanFallback, FallbackPathAllocatesNothing) {
  const Vehicle vehicle = test_vehicle();
  const Environment env = blocked_environment();
  Replanner planner(vehicle, env, test_settings(ReplanFallback::KeepLastFeasible));
  Replanner stopper(vehicle, env, test_settings(ReplanFallback::EmergencyStop));
  ReplanningLoopSettings ls;
  ls.period = 0.05;
  ls.duration = 8.0;
  ls.sample_time = 0.01;
  ReplanningLoop loop(planner, Vector3(0, 0, 1), Vector3::Zero(), Vector3::Zero(), ls);
  ReplannerResult r;
  const Vector3 p0(0, 0, 1), zero = Vector3::Zero();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  int counts[3] = {0, 0, 0};
  test::AllocationCounter counter;
  for (double t = 0; loop.step(goal_at(t)) == Status::Working; t = loop.time()) {
    ++counts[static_cast<int>(loop.result().fallback)];
  }
  for (int i = 0; i < 20; ++i) {
    const double t = 10.0 + i;
    stopper.plan(p0, zero, zero, Goal::point(kGoalA), t, r);
    stopper.plan(p0, Vector3(1, 0, 0), zero, Goal::point(kGoalB), t + 0.1, r);
    ++counts[static_cast<int>(r.fallback)];
    stopper.plan(Vector3(nan, 0, 0), zero, zero, Goal::point(kGoalA), t + 0.2, r);
    stopper.plan(Vector3(0, 0, 0.3), Vector3(0, 0, -6), zero, Goal::point(kGoalA), t + 0.3, r);
    stopper.plan(p0, zero, zero, Goal::point(kGoalA), nan, r);
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(counts[0], 0);
  EXPECT_GT(counts[1], 0);
  EXPECT_GT(counts[2], 0);
}

TEST(ReplanningLoop, StepsSamplesAndSettings) {
  const Vehicle vehicle = test_vehicle();
  Environment env;
  env.half_spaces.push_back(floor_plane(0.0));
  Replanner planner(vehicle, env);
  ReplanningLoopSettings ls;
  ls.period = 0.1;
  ls.duration = 1.0;
  ls.sample_time = 0.02;
  const Vector3 p0(0, 0, 1), v0(0.5, 0, 0);
  ReplanningLoop loop(planner, p0, v0, Vector3::Zero(), ls);
  EXPECT_EQ(loop.calls(), 10);
  EXPECT_EQ(loop.samples_per_period(), 5);
  EXPECT_EQ(loop.samples().rows(), 51);
  EXPECT_EQ(loop.samples().cols(), ReplanningLoop::kColumns);
  int working = 0;
  while (loop.step(Goal::point(Vector3(1, 1, 1.5))) == Status::Working) ++working;
  EXPECT_EQ(working, 10);
  EXPECT_EQ(loop.step(Goal::stop()), Status::Ok);  // over: nothing more is done
  EXPECT_EQ(loop.steps_done(), 10);
  EXPECT_DOUBLE_EQ(loop.time(), 1.0);
  const Matrix& S = loop.samples();
  for (Index k = 0; k < S.rows(); ++k) {
    EXPECT_NEAR(S(k, 0), static_cast<double>(k / 5) * 0.1 + static_cast<double>(k % 5) * 0.02,
                1e-15);
  }
  EXPECT_TRUE(row3(S, 0, 1).isApprox(p0));
  EXPECT_TRUE(row3(S, 0, 4).isApprox(v0));
  EXPECT_TRUE(row3(S, 50, 1).isApprox(loop.position()));
  EXPECT_EQ(S(50, 14), 0.0);
  expect_flown_samples_feasible(S, vehicle, env, ls.sample_time);

  // A duration shorter than a period (even 1e-12 s) flies one period.
  ls.duration = 1e-12;
  ReplanningLoop tiny(planner, p0, v0, Vector3::Zero(), ls);
  EXPECT_EQ(tiny.calls(), 1);
  EXPECT_EQ(tiny.step(Goal::stop()), Status::Working);
  EXPECT_EQ(tiny.step(Goal::stop()), Status::Ok);
  EXPECT_EQ(tiny.samples().rows(), 6);
  // sample_time 0: one sample a period.
  ls.duration = 1.0;
  ls.sample_time = 0.0;
  EXPECT_EQ(ReplanningLoop(planner, p0, v0, Vector3::Zero(), ls).samples().rows(), 11);

  const auto expect_bad = [&](ReplanningLoopSettings b, const char* name) {
    try {
      ReplanningLoop l(planner, p0, v0, Vector3::Zero(), b);
      ADD_FAILURE() << name;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), std::string("ReplanningLoopSettings.") + name);
    }
  };
  ReplanningLoopSettings b = ls;
  b.period = 0.0;
  expect_bad(b, "period");
  b = ls;
  b.duration = -1.0;
  expect_bad(b, "duration");
  b = ls;
  b.duration = std::numeric_limits<double>::infinity();
  expect_bad(b, "duration");
  b = ls;
  b.duration = 1e9;  // 1e10 calls
  expect_bad(b, "duration");
  b = ls;
  b.sample_time = -0.01;
  expect_bad(b, "sample_time");
  EXPECT_THROW(ReplanningLoop(planner, Vector3(std::nan(""), 0, 0), v0, Vector3::Zero(), ls),
               InvalidArgument);
}
