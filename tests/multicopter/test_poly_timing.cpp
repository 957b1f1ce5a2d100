// Time allocation (MINCO gradients, theory.md F.4), yaw, flat-state sampling and time scaling to
// the vehicle's limits (F.2).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "support/alloc_counter.hpp"
#include "trackmpc/core.hpp"
#include "trackmpc/multicopter.hpp"

using namespace trackmpc;
using namespace trackmpc::multicopter;

namespace {

// Waypoints of bench/traj/waypoints_K10.csv (the first K rows; see bench/README.md section 2).
void read_bench(Eigen::Matrix3Xd& q, Vector& T) {
  const std::string name = "/bench/traj/waypoints_K10.csv";
  std::string path = std::string(TRACKMPC_SHARED_DIR) + name;
  if (!std::ifstream(path).good()) path = std::string(TRACKMPC_SOURCE_DIR) + "/../../shared" + name;
  std::ifstream in(path);
  ASSERT_TRUE(in.good()) << path;
  std::vector<Vector3> w;
  std::vector<double> d;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string tag, f;
    std::getline(ss, tag, ',');
    std::vector<double> v;
    while (std::getline(ss, f, ',')) v.push_back(std::stod(f));
    if (tag == "w") w.emplace_back(v[1], v[2], v[3]);
    if (tag == "T") d.push_back(v[1]);
  }
  q.resize(3, static_cast<Index>(w.size()));
  for (std::size_t i = 0; i < w.size(); ++i) q.col(static_cast<Index>(i)) = w[i];
  T = Eigen::Map<Vector>(d.data(), static_cast<Index>(d.size()));
}

}  // namespace

TEST(PolyTiming, PositivityMapIsC2AndInvertible) {
  for (double T : {1e-3, 0.1, 0.5, 0.999, 1.0, 1.5, 7.0, 1e3}) {
    EXPECT_NEAR(time_from_tau(tau_from_time(T)), T, 1e-12 * T);
  }
  for (double tau : {-5.0, -1.0, -1e-3, 1e-3, 0.7, 4.0}) {
    const double h = 1e-6;
    const double fd = (time_from_tau(tau + h) - time_from_tau(tau - h)) / (2 * h);
    EXPECT_NEAR(time_from_tau_derivative(tau), fd, 1e-7);
    EXPECT_GT(time_from_tau(tau), 0.0);
  }
  // C² at 0: T(0) = 1, T'(0) = 1, T''(0) = 1 from both sides.
  const double h = 1e-4;
  const double left2 = (time_from_tau(0) - 2 * time_from_tau(-h) + time_from_tau(-2 * h)) / (h * h);
  const double right2 = (time_from_tau(2 * h) - 2 * time_from_tau(h) + time_from_tau(0)) / (h * h);
  EXPECT_NEAR(left2, 1.0, 1e-3);
  EXPECT_NEAR(right2, 1.0, 1e-3);
  EXPECT_NEAR(time_from_tau_derivative(-1e-12), time_from_tau_derivative(1e-12), 1e-9);
}

TEST(PolyTiming, ObjectiveGradientMatchesFiniteDifferences) {
  Eigen::Matrix3Xd q;
  Vector T;
  read_bench(q, T);
  for (int s : {3, 4}) {
    TimeAllocationSettings set;
    set.time_weight = 50.0;
    TimeAllocator alloc(s, static_cast<int>(T.size()), set);
    double K = 0.0;
    Vector g(T.size());
    ASSERT_EQ(alloc.objective(q, T, K, g), Status::Ok);
    const double h = 1e-4;
    for (Index i = 0; i < T.size(); ++i) {
      auto Kof = [&](double dt) {
        Vector Tp = T;
        Tp(i) += dt;
        double v = 0;
        Vector gg(T.size());
        EXPECT_EQ(alloc.objective(q, Tp, v, gg), Status::Ok);
        return v;
      };
      const double fd = (-Kof(2 * h) + 8 * Kof(h) - 8 * Kof(-h) + Kof(-2 * h)) / (12 * h);
      EXPECT_NEAR(g(i), fd, 1e-6 * std::abs(fd) + 1e-9 * K) << "s=" << s << " i=" << i;
    }
  }
}

TEST(PolyTiming, SingleSegmentOptimumIsAnalytic) {
  // Rest to rest over distance 1: J = 720/T⁵ (s=3), 100800/T⁷ (s=4); K = J + ρT is minimal at
  // T* = ((2s−1)·J(1)/ρ)^(1/(2s)).
  Eigen::Matrix3Xd q = Eigen::Matrix3Xd::Zero(3, 2);
  q(0, 1) = 1.0;
  for (int s : {3, 4}) {
    for (double rho : {1.0, 100.0, 1e4}) {
      TimeAllocationSettings set;
      set.time_weight = rho;
      TimeAllocator alloc(s, 1, set);
      const TimeAllocationResult r = alloc.optimize(q, Vector::Constant(1, 3.0));
      EXPECT_EQ(r.status, Status::Optimal);
      const double J1 = s == 3 ? 720.0 : 100800.0;
      const double Tstar = std::pow((2 * s - 1) * J1 / rho, 1.0 / (2 * s));
      EXPECT_NEAR(alloc.durations()(0), Tstar, 1e-6 * Tstar) << "s=" << s << " rho=" << rho;
      EXPECT_NEAR(r.objective, J1 * std::pow(Tstar, 1 - 2 * s) + rho * Tstar, 1e-9 * r.objective);
      EXPECT_LE(r.objective, r.initial_objective);
    }
  }
}

TEST(PolyTiming, AllocationDecreasesObjectiveToAStationaryPoint) {
  Eigen::Matrix3Xd q;
  Vector T;
  read_bench(q, T);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0.3, 3.0);
  for (int s : {3, 4}) {
    for (double rho : {10.0, 1000.0}) {
      TimeAllocationSettings set;
      set.time_weight = rho;
      TimeAllocator alloc(s, static_cast<int>(T.size()), set);
      Vector T0 = T;
      for (Index i = 0; i < T0.size(); ++i) T0(i) *= u(rng);
      const TimeAllocationResult r = alloc.optimize(q, T0);
      EXPECT_EQ(r.status, Status::Optimal) << to_string(r.status);
      EXPECT_LT(r.objective, r.initial_objective);
      EXPECT_GT(alloc.durations().minCoeff(), 0.0);
      EXPECT_NEAR(r.total_time, alloc.durations().sum(), 1e-12);
      EXPECT_NEAR(r.energy, alloc.trajectory().energy(s), 1e-9 * r.energy);
      // Stationarity in T (the map is a diffeomorphism): ∂K/∂T ≈ 0 relative to ρ.
      double K = 0.0;
      Vector g(T.size());
      const Vector Topt = alloc.durations();
      ASSERT_EQ(alloc.objective(q, Topt, K, g), Status::Ok);
      EXPECT_NEAR(K, r.objective, 1e-9 * K);
      EXPECT_LT(g.cwiseAbs().maxCoeff(), 1e-5 * rho) << "s=" << s;
      // A different start reaches the same objective.
      TimeAllocator other(s, static_cast<int>(T.size()), set);
      const TimeAllocationResult r2 = other.optimize(q, T);
      EXPECT_NEAR(r2.objective, r.objective, 1e-7 * r.objective);
    }
  }
}

TEST(PolyTiming, AllocationIsRealTimeSafeAndRejectsBadInput) {
  Eigen::Matrix3Xd q;
  Vector T;
  read_bench(q, T);
  TimeAllocator alloc(4, static_cast<int>(T.size()));
  {
    test::AllocationCounter counter;
    const TimeAllocationResult r = alloc.optimize(q, T);
    EXPECT_EQ(counter.count(), 0u);
    EXPECT_EQ(r.status, Status::Optimal);
  }
  Vector bad = T;
  bad(2) = -1.0;
  EXPECT_EQ(alloc.optimize(q, bad).status, Status::InvalidInput);
  bad(2) = 0.0;
  EXPECT_EQ(alloc.optimize(q, bad).status, Status::InvalidInput);
  EXPECT_EQ(alloc.optimize(q, Vector::Ones(3)).status, Status::InvalidInput);
  Eigen::Matrix3Xd qn = q;
  qn(0, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(alloc.optimize(qn, T).status, Status::InvalidInput);
  TimeAllocationSettings set;
  set.time_weight = -1.0;
  EXPECT_THROW(TimeAllocator(3, 4, set), InvalidArgument);
  set.time_weight = 1.0;
  set.memory = 0;
  EXPECT_THROW(TimeAllocator(3, 4, set), InvalidArgument);
  EXPECT_THROW(TimeAllocator(0, 4), InvalidArgument);
}

TEST(PolyTiming, TimeScalingMeetsTheVehicleLimits) {
  Eigen::Matrix3Xd q;
  Vector T;
  read_bench(q, T);
  Vehicle veh;  // f in [5, 30] m/s², |ω_xy| ≤ 20 rad/s
  veh.omega_max = 3.0;
  for (int s : {3, 4}) {
    WaypointSolver solver(s, static_cast<int>(T.size()));
    // Much too fast: 0.25 of the file's durations.
    ASSERT_EQ(solver.solve(q, 0.25 * T), Status::Ok);
    FlatTrajectory tr(solver.trajectory(), heading_yaw(solver.trajectory(), 4));
    const LimitReport before = check_limits(tr, veh, 50);
    EXPECT_FALSE(before.feasible);
    const double T_before = tr.total_duration();
    TimeScalingSettings set;
    const TimeScalingResult res = scale_to_limits(tr, veh, set);
    ASSERT_EQ(res.status, Status::Ok);
    EXPECT_GT(res.factor, 1.0);
    EXPECT_NEAR(tr.total_duration(), res.factor * T_before, 1e-9 * T_before);
    EXPECT_TRUE(res.report.feasible);
    EXPECT_LE(res.report.max_thrust, veh.f_max);
    EXPECT_GE(res.report.min_thrust, veh.f_min);
    EXPECT_LE(res.report.max_tilt_rate, veh.omega_max);
    // Dense re-sampling (8x finer, through flatness): within the limits up to 1 %.
    const LimitReport dense = check_limits(tr, veh, 400);
    EXPECT_EQ(dense.status, Status::Ok);
    EXPECT_LE(dense.max_thrust, veh.f_max * 1.01);
    EXPECT_GE(dense.min_thrust, veh.f_min * 0.99);
    EXPECT_LE(dense.max_tilt_rate, veh.omega_max * 1.01);
    // Smallest to the tolerance: a slightly faster trajectory violates a limit.
    EXPECT_FALSE(check_limits(tr, veh, 50, 1.0 - 3 * set.tolerance).feasible);
    // A slow trajectory is sped up (k < 1) and stays feasible.
    ASSERT_EQ(solver.solve(q, 6.0 * T), Status::Ok);
    FlatTrajectory slow(solver.trajectory());
    const TimeScalingResult fast = scale_to_limits(slow, veh);
    ASSERT_EQ(fast.status, Status::Ok);
    EXPECT_LT(fast.factor, 1.0);
    EXPECT_TRUE(check_limits(slow, veh, 50).feasible);
    // Without speed-up the feasible slow trajectory is left alone.
    ASSERT_EQ(solver.solve(q, 6.0 * T), Status::Ok);
    FlatTrajectory slow2(solver.trajectory());
    set.allow_speed_up = false;
    EXPECT_EQ(scale_to_limits(slow2, veh, set).factor, 1.0);
  }
  // Hover itself infeasible: f_min above |g|.
  WaypointSolver solver(3, static_cast<int>(T.size()));
  ASSERT_EQ(solver.solve(q, T), Status::Ok);
  FlatTrajectory tr(solver.trajectory());
  Vehicle weak;
  weak.f_min = 10.0;
  EXPECT_THROW(scale_to_limits(tr, weak), InfeasibleError);
  Vehicle broken;
  broken.mass = -1.0;
  EXPECT_THROW(scale_to_limits(tr, broken), InvalidArgument);
}

TEST(PolyTiming, HeadingYawAndSampling) {
  Eigen::Matrix3Xd q;
  Vector T;
  read_bench(q, T);
  WaypointSolver solver(4, static_cast<int>(T.size()));
  ASSERT_EQ(solver.solve(q, T), Status::Ok);
  const PiecewisePolynomial& pos = solver.trajectory();
  const PiecewisePolynomial1 yaw = heading_yaw(pos, 4);
  ASSERT_EQ(yaw.num_segments(), pos.num_segments());
  for (int j = 1; j < pos.num_segments(); ++j) {
    const Vector3 v = pos.evaluate(pos.start_time(j), 1);
    const double heading = std::atan2(v.y(), v.x());
    const double y = yaw.evaluate(pos.start_time(j))(0);
    EXPECT_NEAR(std::remainder(y - heading, 2 * M_PI), 0.0, 1e-9) << j;
    // Unwrapped: consecutive knots differ by at most π.
    EXPECT_LE(std::abs(y - yaw.evaluate(pos.start_time(j - 1))(0)), M_PI + 1e-12);
  }
  EXPECT_NEAR(yaw.evaluate(0.0, 1)(0), 0.0, 1e-12);  // at rest at the ends
  FlatTrajectory tr(pos, yaw);
  Vehicle veh;
  const auto samples = tr.sample(100.0, veh);
  const Index expected = static_cast<Index>(std::floor(tr.total_duration() * 100.0)) + 2;
  EXPECT_EQ(samples.time.size(), expected);
  EXPECT_NEAR(samples.time(samples.time.size() - 1), tr.total_duration(), 1e-12);
  for (std::size_t k = 0; k < samples.states.size(); ++k) {
    ASSERT_EQ(samples.states[k].status, Status::Ok);
    FlatState st;
    ASSERT_EQ(tr.state(samples.time(static_cast<Index>(k)), veh, st), Status::Ok);
    EXPECT_LT((st.body_rates - samples.states[k].body_rates).norm(), 1e-12);
    EXPECT_NEAR(samples.outputs[k].yaw, yaw.evaluate(samples.time(static_cast<Index>(k)))(0),
                1e-12);
  }
  // Durations must match; rates must be positive.
  PiecewisePolynomial1 other = yaw;
  other.scale_time(1.1);
  EXPECT_THROW(FlatTrajectory(pos, other), InvalidArgument);
  EXPECT_THROW(tr.sample(0.0, veh), InvalidArgument);
  EXPECT_THROW(FlatTrajectory{PiecewisePolynomial{}}, InvalidArgument);
  // Real-time evaluation of states does not allocate.
  FlatState st;
  double sink = 0;
  test::AllocationCounter counter;
  for (int k = 0; k < 1000; ++k) {
    tr.state(0.001 * k * tr.total_duration(), veh, st);
    sink += st.thrust;
  }
  const LimitReport rep = check_limits(tr, veh, 50);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink + rep.max_thrust));
}
