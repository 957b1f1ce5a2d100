// Time-optimal jerk-limited rest-to-rest motion (include/trackmpc/multicopter/jerk_limited.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support/alloc_counter.hpp"
#include "trackmpc/multicopter/jerk_limited.hpp"
#include "trackmpc/sets/lp_solver.hpp"

using namespace trackmpc;
using namespace trackmpc::multicopter;

namespace {

struct Instance {
  Vector3 p0, p1;
  double duration;  // ruckig's optimal duration (last column)
};

// ../shared/bench/traj/ruckig_R1_first1000.csv: current and target positions at rest, per-axis
// limits v 5, a 10, j 50 (bench README section 2).
std::vector<Instance> read_ruckig_instances() {
  const std::string path = std::string(TRACKMPC_SHARED_DIR) + "/bench/traj/ruckig_R1_first1000.csv";
  std::ifstream in(path);
  std::vector<Instance> out;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f;
    std::vector<double> v;
    while (std::getline(ss, f, ',')) v.push_back(std::stod(f));
    if (v.size() != 20) continue;
    Instance inst;
    inst.p0 = Vector3(v[1], v[2], v[3]);
    inst.p1 = Vector3(v[10], v[11], v[12]);
    inst.duration = v[19];
    out.push_back(inst);
  }
  return out;
}

// Samples the axis densely and checks limits, continuity and the end states.
void check_axis(const JerkLimitedAxis& ax, double p0, double p1, const JerkLimits& l) {
  const double T = ax.duration();
  const int n = 2000;
  AxisState prev;
  ASSERT_EQ(ax.evaluate(0.0, prev), Status::Ok);
  EXPECT_EQ(prev.p, p0);
  const double dt = T / n;
  for (int i = 1; i <= n; ++i) {
    AxisState s;
    ASSERT_EQ(ax.evaluate(i * dt, s), Status::Ok);
    EXPECT_LE(std::abs(s.v), l.v_max * (1 + 1e-9)) << "t = " << i * dt;
    EXPECT_LE(std::abs(s.a), l.a_max * (1 + 1e-9)) << "t = " << i * dt;
    EXPECT_LE(std::abs(s.j), l.j_max * (1 + 1e-12));
    // Continuity of p, v, a between samples (bounded by the limits of the next derivative).
    EXPECT_LE(std::abs(s.p - prev.p), l.v_max * dt * (1 + 1e-9) + 1e-12);
    EXPECT_LE(std::abs(s.v - prev.v), l.a_max * dt * (1 + 1e-9) + 1e-12);
    EXPECT_LE(std::abs(s.a - prev.a), l.j_max * dt * (1 + 1e-9) + 1e-12);
    prev = s;
  }
  // Just before the end the integrated profile meets the target at rest.
  AxisState end;
  ax.evaluate(T * (1 - 1e-12), end);
  EXPECT_NEAR(end.p, p1, 1e-9 * std::max(1.0, std::abs(p1)));
  EXPECT_NEAR(end.v, 0.0, 1e-9);
  EXPECT_NEAR(end.a, 0.0, 1e-8);
}

}  // namespace

TEST(JerkLimited, ReproducesRuckigDurationsOnTheBenchmark) {
  const auto instances = read_ruckig_instances();
  ASSERT_EQ(instances.size(), 1000u) << "benchmark file not found under " << TRACKMPC_SHARED_DIR;
  const JerkLimits l{5.0, 10.0, 50.0};
  JerkLimitedTrajectory traj;
  double worst = 0.0;
  int cruise = 0, accel_limited = 0;
  for (const auto& inst : instances) {
    ASSERT_EQ(traj.plan(inst.p0, inst.p1, l), Status::Ok);
    worst = std::max(worst, std::abs(traj.duration() - inst.duration) / inst.duration);
    const auto& ax = traj.axis(traj.limiting_axis());
    cruise += ax.reaches_velocity_limit();
    accel_limited += ax.reaches_acceleration_limit();
  }
  EXPECT_LT(worst, 1e-9);
  // The instances exercise every profile type (v limit reached, only a reached, neither).
  EXPECT_GT(cruise, 0);
  EXPECT_GT(accel_limited, cruise);
  EXPECT_LT(accel_limited, 1000);
}

TEST(JerkLimited, RandomProfilesRespectLimitsAndEndAtRest) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pos(-20.0, 20.0), lim(0.05, 3.0);
  for (int trial = 0; trial < 300; ++trial) {
    const JerkLimits l{std::exp(lim(rng)) - 0.5, std::exp(lim(rng)) - 0.5,
                       std::exp(lim(rng)) - 0.5};
    const double p0 = pos(rng), p1 = trial % 10 == 0 ? p0 + 1e-6 * pos(rng) : pos(rng);
    JerkLimitedAxis ax;
    ASSERT_EQ(ax.plan(p0, p1, l), Status::Ok);
    SCOPED_TRACE("trial " + std::to_string(trial));
    check_axis(ax, p0, p1, l);
    // The peak acceleration hits a_max iff the constant-acceleration segment exists; the peak
    // velocity hits v_max iff the cruise segment exists: a profile that reaches neither is
    // the pure-jerk one of minimal time 4 (D / 2J)^(1/3).
    const auto& d = ax.segment_durations();
    if (!ax.reaches_velocity_limit() && !ax.reaches_acceleration_limit()) {
      EXPECT_NEAR(ax.minimum_duration(), 4.0 * std::cbrt(std::abs(p1 - p0) / (2.0 * l.j_max)),
                  1e-12 * std::max(1.0, ax.minimum_duration()));
    }
    EXPECT_NEAR(d[0], d[2], 1e-15);
    EXPECT_NEAR(d[4], d[6], 1e-15);
    // Slowed down, the axis still meets the limits and the end points.
    ASSERT_EQ(ax.stretch(ax.minimum_duration() * 1.7 + 0.1), Status::Ok);
    check_axis(ax, p0, p1, l);
  }
}

// Independent check of time optimality: with N piecewise-constant jerk values on [0, T'], is
// there a rest-to-rest motion over D meeting |v| ≤ V and |a| ≤ A at the grid points? An LP
// (Clp) decides. Restricting the jerk to the grid can only cost time, checking v and a only at
// grid points can gain at most O(h), so the LP must be infeasible 3 % below the planned minimum
// time and feasible 3 % above it.
bool lp_feasible(double D, const JerkLimits& l, double T, int N) {
  const double h = T / N;
  Eigen::Matrix3d Phi;
  Phi << 1, h, h * h / 2, 0, 1, h, 0, 0, 1;
  const Vector3 Gam(h * h * h / 6, h * h / 2, h);
  Matrix M = Matrix::Zero(3, N);  // state at grid k = M j
  Matrix A_in(4 * N, N);
  Vector b_in(4 * N);
  for (int k = 0; k < N; ++k) {
    M = Phi * M;
    M.col(k) += Gam;
    A_in.row(4 * k) = M.row(1);
    A_in.row(4 * k + 1) = -M.row(1);
    A_in.row(4 * k + 2) = M.row(2);
    A_in.row(4 * k + 3) = -M.row(2);
    b_in.segment(4 * k, 4) << l.v_max, l.v_max, l.a_max, l.a_max;
  }
  const Vector3 end(D, 0, 0);
  sets::LpSolver lp;
  const auto r = lp.solve(Vector::Zero(N), A_in, b_in, M, end, Vector::Constant(N, -l.j_max),
                          Vector::Constant(N, l.j_max));
  return r.status == sets::LpStatus::Optimal;
}

TEST(JerkLimited, MinimumTimeAgreesWithAnLpOnATimeGrid) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.2, 5.0);
  for (int trial = 0; trial < 16; ++trial) {
    const JerkLimits l{u(rng), u(rng), u(rng)};
    const double D = u(rng);
    JerkLimitedAxis ax;
    ASSERT_EQ(ax.plan(0.0, D, l), Status::Ok);
    const double T = ax.minimum_duration();
    SCOPED_TRACE("trial " + std::to_string(trial));
    EXPECT_FALSE(lp_feasible(D, l, 0.97 * T, 100));
    EXPECT_TRUE(lp_feasible(D, l, 1.03 * T, 100));
    // Symmetry: at half time the axis is half way with zero acceleration.
    AxisState mid;
    ax.evaluate(T / 2, mid);
    EXPECT_NEAR(mid.p, D / 2, 1e-9 * D);
    EXPECT_NEAR(mid.a, 0.0, 1e-9 * l.a_max);
  }
}

TEST(JerkLimited, AxesArriveTogetherWithinTheirLimits) {
  const std::array<JerkLimits, 3> l{JerkLimits{5, 10, 50}, JerkLimits{2, 3, 7},
                                    JerkLimits{1, 20, 100}};
  JerkLimitedTrajectory traj;
  ASSERT_EQ(traj.plan(Vector3(0, 0, 0), Vector3(4, -1, 0.5), l), Status::Ok);
  const double T = traj.duration();
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(traj.axis(k).duration(), T);
    EXPECT_LE(traj.axis(k).minimum_duration(), T);
  }
  EXPECT_EQ(traj.axis(traj.limiting_axis()).minimum_duration(), T);
  Vector3 p, v, a, j;
  for (int i = 0; i <= 500; ++i) {
    ASSERT_EQ(traj.evaluate(T * i / 500.0, p, v, a, j), Status::Ok);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(std::abs(v(k)), l[k].v_max * (1 + 1e-9));
      EXPECT_LE(std::abs(a(k)), l[k].a_max * (1 + 1e-9));
      EXPECT_LE(std::abs(j(k)), l[k].j_max * (1 + 1e-9));
    }
  }
  traj.evaluate(T + 1.0, p, v, a, j);
  EXPECT_EQ(p, Vector3(4, -1, 0.5));
  EXPECT_EQ(v, Vector3::Zero());
  traj.evaluate(-1.0, p, v, a, j);
  EXPECT_EQ(p, Vector3::Zero());
}

TEST(JerkLimited, PlanAndEvaluateDoNotAllocate) {
  const auto instances = read_ruckig_instances();
  ASSERT_FALSE(instances.empty());
  JerkLimitedTrajectory traj;
  Vector3 p, v, a, j;
  test::AllocationCounter counter;
  for (const auto& inst : instances) {
    traj.plan(inst.p0, inst.p1, JerkLimits{5, 10, 50});
    traj.evaluate(0.3 * traj.duration(), p, v, a, j);
  }
  EXPECT_EQ(counter.count(), 0u);
}

TEST(JerkLimited, BadInputReturnsInvalidInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  JerkLimitedAxis ax;
  AxisState s;
  EXPECT_EQ(ax.evaluate(0.0, s), Status::InvalidInput);  // not planned
  EXPECT_EQ(ax.plan(nan, 1.0, {}), Status::InvalidInput);
  EXPECT_EQ(ax.plan(0.0, inf, {}), Status::InvalidInput);
  EXPECT_EQ(ax.plan(0.0, 1.0, JerkLimits{0.0, 1.0, 1.0}), Status::InvalidInput);
  EXPECT_EQ(ax.plan(0.0, 1.0, JerkLimits{1.0, -1.0, 1.0}), Status::InvalidInput);
  EXPECT_EQ(ax.plan(0.0, 1.0, JerkLimits{1.0, 1.0, nan}), Status::InvalidInput);
  EXPECT_FALSE(ax.valid());
  ASSERT_EQ(ax.plan(0.0, 1.0, {}), Status::Ok);
  EXPECT_EQ(ax.stretch(0.5 * ax.minimum_duration()), Status::InvalidInput);
  EXPECT_EQ(ax.stretch(nan), Status::InvalidInput);
  EXPECT_EQ(ax.evaluate(nan, s), Status::InvalidInput);
  ASSERT_EQ(ax.plan(2.0, 2.0, {}), Status::Ok);  // zero distance: zero duration, at rest
  EXPECT_EQ(ax.duration(), 0.0);
  ASSERT_EQ(ax.evaluate(1.0, s), Status::Ok);
  EXPECT_EQ(s.p, 2.0);
  JerkLimitedTrajectory traj;
  EXPECT_EQ(traj.plan(Vector3(0, nan, 0), Vector3::Zero(), JerkLimits{}), Status::InvalidInput);
  EXPECT_FALSE(traj.valid());
  Vector3 p, v, a, j;
  EXPECT_EQ(traj.evaluate(0.0, p, v, a, j), Status::InvalidInput);
}
