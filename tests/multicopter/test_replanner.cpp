// Replanner: feasible, cheapest among feasible candidates, goals, statistics, bad input,
// and the real-time contract.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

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

Environment test_environment() {
  Environment env;
  env.half_spaces.push_back(floor_plane(0.0));
  env.obstacles.push_back(Box{Vector3(0.5, -0.5, 0.0), Vector3(1.5, 0.5, 2.5)});
  return env;
}

// Independent check of a returned primitive: dense samples of thrust and rate within limits,
// above the floor, outside the obstacle.
void expect_feasible_by_sampling(const MotionPrimitive& p, const Vehicle& v,
                                 const Environment& env) {
  const double T = p.duration();
  for (int i = 0; i <= 1000; ++i) {
    const double t = T * i / 1000;
    const Vector3 fv = p.acceleration(t) - v.gravity, j = p.jerk(t);
    const double f = fv.norm();
    const Vector3 z = fv / f;
    ASSERT_LE(f, v.f_max * (1 + 1e-12));
    ASSERT_GE(f, v.f_min * (1 - 1e-12));
    ASSERT_LE((j - z.dot(j) * z).norm() / f, v.omega_max * (1 + 1e-9));
    const Vector3 x = p.position(t);
    for (const auto& h : env.half_spaces) ASSERT_GT(h.normal.dot(x - h.point), 0.0);
    for (const auto& b : env.obstacles) ASSERT_FALSE(b.contains(x));
  }
}

}  // namespace

TEST(Replanner, CheapestFeasibleAndAgreesWithBruteForce) {
  Vehicle v;
  const Environment env = test_environment();
  ReplannerSettings s;
  s.num_durations = 12;
  s.min_duration = 0.4;
  s.max_duration = 3.0;
  s.duration_weight = 2.0;
  ReplannerSettings s_all = s;
  s_all.test_all = true;
  Replanner early(v, env, s), all(v, env, s_all);
  const FeasibilityChecker checker(v, s.min_section);
  std::mt19937_64 rng(4);
  int found = 0, infeasible = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Vector3 p0 = Vector3(-1.5, 0, 1) + uniform3(rng, -0.5, 0.5);
    const Vector3 v0 = uniform3(rng, -2, 2), a0 = uniform3(rng, -3, 3);
    const Goal goal = (trial % 3 == 0) ? Goal::point(Vector3(2.5, 0, 1) + uniform3(rng, -1, 1))
                      : (trial % 3 == 1)
                          ? Goal::stop()
                          : Goal::region_at_rest(Box{Vector3(2, -1, 0.5), Vector3(3, 1, 1.5)});
    ReplannerResult r1, r2;
    const Status st = early.plan(p0, v0, a0, goal, 0.0, r1);
    ASSERT_EQ(all.plan(p0, v0, a0, goal, 0.0, r2), st);
    EXPECT_EQ(r1.candidates_generated, r2.candidates_generated);
    EXPECT_EQ(r2.candidates_tested, r2.candidates_generated);
    EXPECT_LE(r1.candidates_tested, r1.candidates_generated);
    // Brute force over every candidate the grid defines.
    double best = std::numeric_limits<double>::infinity();
    int n_feasible = 0;
    const int m = goal.kind == Goal::Kind::Region ? s.region_samples : 1;
    for (double T : early.durations()) {
      for (int e = 0; e < m * m * m; ++e) {
        EndState end = goal.kind == Goal::Kind::Stop
                           ? EndState::stop()
                           : EndState::full(goal.position, goal.velocity, goal.acceleration);
        if (goal.kind == Goal::Kind::Region) {
          const int idx[3] = {e % m, (e / m) % m, e / (m * m)};
          for (int k = 0; k < 3; ++k) {
            end.position[k] = goal.region.lower[k] +
                              (goal.region.upper[k] - goal.region.lower[k]) * (idx[k] + 0.5) / m;
          }
        }
        MotionPrimitive p;
        ASSERT_EQ(p.generate(p0, v0, a0, end, T), Status::Ok);
        if (checker.check_input(p) == InputFeasibility::Feasible && checker.check_velocity(p) &&
            check_collision(p, env) == CollisionVerdict::Free) {
          ++n_feasible;
          best = std::min(best, p.cost() + s.duration_weight * T);
        }
      }
    }
    EXPECT_EQ(r2.candidates_feasible, n_feasible);
    if (n_feasible == 0) {
      EXPECT_EQ(st, Status::PrimalInfeasible);
      ++infeasible;
      continue;
    }
    ASSERT_EQ(st, Status::Ok);
    ++found;
    EXPECT_EQ(r1.candidates_feasible, 1);
    EXPECT_NEAR(r1.cost, best, 1e-12 * (1 + best));
    EXPECT_NEAR(r2.cost, best, 1e-12 * (1 + best));
    EXPECT_EQ(r1.primitive.duration(), r2.primitive.duration());
    EXPECT_EQ(r2.rejected_thrust_high + r2.rejected_thrust_low + r2.rejected_rates +
                  r2.rejected_indeterminable + r2.rejected_velocity + r2.rejected_position +
                  r2.candidates_feasible,
              r2.candidates_tested);
    expect_feasible_by_sampling(r1.primitive, v, env);
    // The goal is reached.
    const MotionPrimitive& p = r1.primitive;
    const double T = p.duration();
    EXPECT_TRUE(p.initial_position().isApprox(p0));
    if (goal.kind == Goal::Kind::Stop) {
      EXPECT_LT(p.velocity(T).norm(), 1e-9);
      EXPECT_LT(p.acceleration(T).norm(), 1e-9);
    } else if (goal.kind == Goal::Kind::Region) {
      EXPECT_TRUE(goal.region.contains(p.position(T)));
      EXPECT_LT(p.velocity(T).norm(), 1e-9);
    } else {
      EXPECT_LT((p.position(T) - goal.position).norm(), 1e-9);
    }
    EXPECT_GE(r1.solve_time_us, 0.0);
  }
  EXPECT_GT(found, 150);
  RecordProperty("found", found);
  RecordProperty("infeasible", infeasible);
}

TEST(Replanner, SpeedLimitAndInfeasibleGoal) {
  Vehicle v;
  v.v_max = 1.0;
  Environment env;
  env.half_spaces.push_back(floor_plane(0.0));
  ReplannerSettings s;
  Replanner planner(v, env, s);
  ReplannerResult r;
  // Rest to rest over d in T peaks at 1.875 d/T: 1.5 m in 3 s is allowed, 10 m is not.
  ASSERT_EQ(planner.plan(Vector3(0, 0, 1), Vector3::Zero(), Vector3::Zero(),
                         Goal::point(Vector3(1.5, 0, 1)), 0.0, r),
            Status::Ok);
  EXPECT_LE(max_speed(r.primitive), 1.0);
  EXPECT_EQ(planner.plan(Vector3(0, 0, 1), Vector3::Zero(), Vector3::Zero(),
                         Goal::point(Vector3(10, 0, 1)), 0.0, r),
            Status::PrimalInfeasible);
  EXPECT_EQ(r.candidates_feasible, 0);
  EXPECT_GT(r.rejected_velocity, 0);
  EXPECT_EQ(r.candidates_tested, r.candidates_generated);
  // The replanner's fallback: the plan of the previous call (same t_now), continued from 0 s.
  EXPECT_EQ(r.fallback, ReplanFallbackUsed::LastFeasible);
  EXPECT_TRUE(r.flyable);
  EXPECT_EQ(r.plan_age, 0.0);
  EXPECT_LT((r.primitive.position(r.primitive.duration()) - Vector3(1.5, 0, 1)).norm(), 1e-9);
  // A goal below the floor.
  EXPECT_EQ(planner.plan(Vector3(0, 0, 1), Vector3::Zero(), Vector3::Zero(),
                         Goal::point(Vector3(0, 0, -0.2)), 0.0, r),
            Status::PrimalInfeasible);
  EXPECT_GT(r.rejected_position, 0);
}

TEST(Replanner, BadInput) {
  Vehicle v;
  Environment env;
  ReplannerSettings s;
  Vehicle bad = v;
  bad.f_min = 40;  // > f_max
  try {
    Replanner p(bad, env, s);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "Vehicle.f_max");
  }
  ReplannerSettings b = s;
  b.min_duration = -1;
  EXPECT_THROW(Replanner(v, env, b), InvalidArgument);
  b = s;
  b.max_duration = 0.1;  // < min_duration
  try {
    Replanner p(v, env, b);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "ReplannerSettings.max_duration");
  }
  b = s;
  b.num_durations = 0;
  EXPECT_THROW(Replanner(v, env, b), InvalidArgument);
  b = s;
  b.region_samples = 0;
  EXPECT_THROW(Replanner(v, env, b), InvalidArgument);
  b = s;
  b.min_section = 0;
  EXPECT_THROW(Replanner(v, env, b), InvalidArgument);
  Environment bad_env;
  bad_env.obstacles.push_back(Box{Vector3::Ones(), Vector3::Zero()});
  EXPECT_THROW(Replanner(v, bad_env, s), InvalidArgument);

  Replanner planner(v, env, s);
  ReplannerResult r;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(
      planner.plan(Vector3(nan, 0, 0), Vector3::Zero(), Vector3::Zero(), Goal::stop(), 0.0, r),
      Status::InvalidInput);
  EXPECT_EQ(r.status, Status::InvalidInput);
  EXPECT_EQ(planner.plan(Vector3::Zero(), Vector3::Zero(), Vector3::Zero(),
                         Goal::point(Vector3(nan, 0, 1)), 0.0, r),
            Status::InvalidInput);
  EXPECT_EQ(planner.plan(Vector3::Zero(), Vector3::Zero(), Vector3::Zero(),
                         Goal::region_at_rest(Box{Vector3::Ones(), Vector3::Zero()}), 0.0, r),
            Status::InvalidInput);
  // A NaN in a free component of the goal is ignored.
  Goal g = Goal::point_only(Vector3(1, 0, 1));
  g.velocity[0] = nan;
  EXPECT_EQ(planner.plan(Vector3(0, 0, 1), Vector3::Zero(), Vector3::Zero(), g, 0.0, r),
            Status::Ok);
}

TEST(Replanner, PlanAllocatesNothing) {
  Vehicle v;
  ReplannerSettings s;
  s.test_all = true;
  Replanner planner(v, test_environment(), s);
  ReplannerResult r;
  std::mt19937_64 rng(8);
  std::vector<Vector3> starts;
  for (int i = 0; i < 50; ++i) starts.push_back(Vector3(-1.5, 0, 1) + uniform3(rng, -0.3, 0.3));
  int ok = 0;
  test::AllocationCounter counter;
  for (const auto& p0 : starts) {
    ok += planner.plan(p0, Vector3(1, 0, 0), Vector3::Zero(), Goal::point(Vector3(-1.5, 1.5, 1.5)),
                       0.0, r) == Status::Ok;
    ok += planner.plan(p0, Vector3(1, 0, 0), Vector3::Zero(), Goal::stop(false), 0.0, r) ==
          Status::Ok;
    ok += planner.plan(p0, Vector3(1, 0, 0), Vector3::Zero(),
                       Goal::region_at_rest(Box{Vector3(-2, 1, 0.5), Vector3(-1, 2, 1.5)}), 0.0,
                       r) == Status::Ok;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(ok, 100);
  EXPECT_EQ(planner.max_candidates(), s.num_durations * 27);
}
