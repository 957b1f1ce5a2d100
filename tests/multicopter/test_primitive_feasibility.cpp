// Input feasibility, speed and position tests of motion primitives (theory.md F.1), checked
// against dense sampling with the exact thrust and the flatness body rate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "multicopter/primitive_poly.hpp"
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

// The published demo of the reference repository (theory F.1).
MotionPrimitive published_demo() {
  MotionPrimitive p;
  p.generate(Vector3(0, 0, 2), Vector3::Zero(), Vector3::Zero(),
             EndState::full(Vector3(1, 0, 1), Vector3(0, 0, 1), Vector3(0, 9.81, 0)), 1.0);
  return p;
}

Vehicle demo_vehicle() {
  Vehicle v;
  v.f_min = 5;
  v.f_max = 25;
  v.omega_max = 20;
  v.gravity = Vector3(0, 0, -9.81);
  return v;
}

// Dense profile: thrust f = ‖a − g‖ and |ω_xy| = ‖j − (z·j)z‖/f at t = T·i/n, written
// independently of the library's helper.
struct Profile {
  double f_min = std::numeric_limits<double>::infinity(), f_max = 0, rate_max = 0;
  double jerk_bound = 0;  // upper bound of ‖j‖ on [0, T] (Lipschitz constant of f)
};

Profile sample(const MotionPrimitive& p, const Vector3& g, int n) {
  Profile r;
  const double T = p.duration();
  for (int i = 0; i <= n; ++i) {
    const double t = T * i / n;
    const Vector3 fv = p.acceleration(t) - g;
    const Vector3 j = p.jerk(t);
    const double f = fv.norm();
    const Vector3 z = fv / f;
    r.f_min = std::min(r.f_min, f);
    r.f_max = std::max(r.f_max, f);
    r.rate_max = std::max(r.rate_max, (j - z.dot(j) * z).norm() / f);
  }
  double jb2 = 0;
  for (int k = 0; k < 3; ++k) {  // max |j_k| of a quadratic: ends and vertex
    const double a = p.alpha()[k], b = p.beta()[k], c = p.gamma()[k];
    double m = std::max(std::abs(c), std::abs(c + b * T + a * T * T / 2));
    if (a != 0 && -b / a > 0 && -b / a < T) m = std::max(m, std::abs(c - b * b / (2 * a)));
    jb2 += m * m;
  }
  r.jerk_bound = std::sqrt(jb2);
  return r;
}

}  // namespace

TEST(PrimitiveFeasibility, PublishedDemo) {
  const MotionPrimitive p = published_demo();
  ASSERT_TRUE(p.valid());
  const FeasibilityChecker checker(demo_vehicle(), 0.02);
  EXPECT_EQ(checker.check_input(p), InputFeasibility::Feasible);
  EXPECT_TRUE(stays_in_half_space(p, floor_plane(0.0)));
  EXPECT_GT(min_half_space_distance(p, floor_plane(0.0)), 0.0);

  const Profile prof = sample(p, demo_vehicle().gravity, 4096);
  ASSERT_LT(prof.f_max, 25.0);
  ASSERT_GT(prof.f_min, 5.0);
  ASSERT_LT(prof.rate_max, 20.0);
  Vehicle v = demo_vehicle();
  v.f_max = 0.9 * prof.f_max;
  EXPECT_EQ(FeasibilityChecker(v).check_input(p), InputFeasibility::InfeasibleThrustHigh);
  v = demo_vehicle();
  v.f_min = 1.1 * prof.f_min;
  EXPECT_EQ(FeasibilityChecker(v).check_input(p), InputFeasibility::InfeasibleThrustLow);
  v = demo_vehicle();
  v.omega_max = 0.9 * prof.rate_max;
  EXPECT_EQ(FeasibilityChecker(v).check_input(p), InputFeasibility::InfeasibleRates);
  // A limit just above the true maximum rate: the conservative bound cannot prove it within
  // Δt_min, so the verdict is Feasible or Indeterminable, never a false infeasible.
  v.omega_max = 1.0001 * prof.rate_max;
  const auto verdict = FeasibilityChecker(v).check_input(p);
  EXPECT_TRUE(verdict == InputFeasibility::Feasible || verdict == InputFeasibility::Indeterminable)
      << to_string(verdict);
  // A floor above the path's lowest point.
  EXPECT_FALSE(stays_in_half_space(p, floor_plane(1.5)));
  EXPECT_STREQ(to_string(InputFeasibility::InfeasibleRates), "infeasible: body rates");
}

// 100 000 seeded random primitives (the benchmark's distribution, random modes and random
// limits). Feasible must hold at every dense sample; every infeasible verdict must have a
// witness; and a primitive violating the limits at a sample is never called feasible.
TEST(PrimitiveFeasibility, ConservativeAgainstDenseSampling100k) {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Vector3 g(0, 0, -9.81);
  int counts[5] = {0, 0, 0, 0, 0};
  int sampled_feasible = 0, proven = 0;
  const int n_cases = 100000, n_samples = 512;  // section ends are dyadic: T·i/512 hits them
  for (int i = 0; i < n_cases; ++i) {
    Vector3 p0(4 * u(rng) - 2, 4 * u(rng) - 2, 1 + 2 * u(rng));
    const Vector3 v0 = uniform3(rng, -2, 2), a0 = uniform3(rng, -2, 2);
    Vector3 pf(4 * u(rng) - 2, 4 * u(rng) - 2, 1 + 2 * u(rng));
    const Vector3 vf = uniform3(rng, -2, 2), af = uniform3(rng, -2, 2);
    const double T = 1 + 2 * u(rng);
    const std::uint8_t modes[3] = {fix::all, fix::position | fix::velocity, fix::position};
    EndState e = EndState::with_mask(pf, vf, af, modes[i % 3]);
    MotionPrimitive p;
    ASSERT_EQ(p.generate(p0, v0, a0, e, T), Status::Ok);
    Vehicle v;
    v.f_min = 1 + 9 * u(rng);
    v.f_max = 12 + 23 * u(rng);
    v.omega_max = 0.5 + 24.5 * u(rng);
    const FeasibilityChecker checker(v, 0.02);
    const InputFeasibility verdict = checker.check_input(p);
    ++counts[static_cast<int>(verdict)];
    const Profile prof = sample(p, g, n_samples);
    const double slack = prof.jerk_bound * T / n_samples / 2;  // |df/dt| <= ‖j‖
    const bool samples_ok =
        prof.f_max <= v.f_max && prof.f_min >= v.f_min && prof.rate_max <= v.omega_max;
    sampled_feasible += samples_ok;
    switch (verdict) {
      case InputFeasibility::Feasible:
        ++proven;
        ASSERT_LE(prof.f_max, v.f_max * (1 + 1e-12)) << "case " << i;
        ASSERT_GE(prof.f_min, v.f_min * (1 - 1e-12)) << "case " << i;
        ASSERT_LE(prof.rate_max, v.omega_max * (1 + 1e-9)) << "case " << i;
        break;
      case InputFeasibility::InfeasibleThrustHigh:
        ASSERT_GE(prof.f_max + slack, v.f_max) << "case " << i;
        break;
      case InputFeasibility::InfeasibleThrustLow:
        ASSERT_LE(prof.f_min - slack, v.f_min) << "case " << i;
        break;
      case InputFeasibility::InfeasibleRates:
        // The rate is evaluated exactly at dyadic section ends, which the samples include.
        ASSERT_GE(prof.rate_max, v.omega_max * (1 - 1e-9)) << "case " << i;
        break;
      case InputFeasibility::Indeterminable: break;
    }
  }
  // Every verdict occurs, and the test is not uselessly conservative.
  for (int c = 0; c < 5; ++c) EXPECT_GT(counts[c], 100) << to_string(InputFeasibility(c));
  EXPECT_GT(proven, 0.9 * sampled_feasible);
  RecordProperty("feasible", counts[0]);
  RecordProperty("thrust_high", counts[1]);
  RecordProperty("thrust_low", counts[2]);
  RecordProperty("rates", counts[3]);
  RecordProperty("indeterminable", counts[4]);
  RecordProperty("sampled_feasible", sampled_feasible);
}

TEST(PrimitiveFeasibility, InvalidInputs) {
  Vehicle v = demo_vehicle();
  v.f_min = 30;  // > f_max
  try {
    FeasibilityChecker c(v);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "Vehicle.f_max");
  }
  EXPECT_THROW(FeasibilityChecker(demo_vehicle(), 0.0), InvalidArgument);
  EXPECT_THROW(FeasibilityChecker(demo_vehicle(), std::nan("")), InvalidArgument);
  v = demo_vehicle();
  v.omega_max = -1;
  EXPECT_THROW(FeasibilityChecker{v}, InvalidArgument);
  const FeasibilityChecker checker(demo_vehicle());
  const MotionPrimitive invalid;
  EXPECT_EQ(checker.check_input(invalid), InputFeasibility::Indeterminable);
  EXPECT_FALSE(checker.check_velocity(invalid));
  EXPECT_TRUE(std::isnan(max_speed(invalid)));
  EXPECT_FALSE(stays_in_half_space(invalid, floor_plane()));
  EXPECT_FALSE(avoids_box(invalid, Box{Vector3::Zero(), Vector3::Ones()}));
  EXPECT_FALSE(stays_inside_box(invalid, Box{Vector3::Zero(), Vector3::Ones()}));
  EXPECT_EQ(check_collision(invalid, Environment{}), CollisionVerdict::InvalidPrimitive);
}

TEST(PrimitiveFeasibility, RootIsolation) {
  // Polynomials with known real roots, degree 2..8, roots inside and outside the interval.
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 4.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const int deg = 2 + trial % 7;
    double r[8];
    for (int i = 0; i < deg; ++i) r[i] = u(rng);
    double c[9] = {1, 0, 0, 0, 0, 0, 0, 0, 0};  // Π (t − r_i), ascending
    for (int i = 0; i < deg; ++i) {
      for (int k = i + 1; k >= 1; --k) c[k] = c[k - 1] - r[i] * c[k];
      c[0] *= -r[i];
    }
    std::sort(r, r + deg);
    double expect[8];
    int ne = 0;
    for (int i = 0; i < deg; ++i)
      if (r[i] > 0 && r[i] < 3) expect[ne++] = r[i];
    // Skip near-multiple roots (their isolation is ill-conditioned by nature).
    bool close = false;
    for (int i = 0; i + 1 < deg; ++i) close |= r[i + 1] - r[i] < 1e-2;
    if (close) continue;
    double got[8];
    const int n = detail::roots_in_interval(c, deg, 0.0, 3.0, got);
    ASSERT_EQ(n, ne) << "trial " << trial;
    for (int i = 0; i < n; ++i) EXPECT_NEAR(got[i], expect[i], 1e-7) << "trial " << trial;
  }
}

TEST(PrimitiveFeasibility, SpeedHalfSpaceAndBoxesAgainstSampling) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int box_hits = 0, box_free = 0, hs_in = 0, hs_out = 0, inside = 0;
  for (int i = 0; i < 20000; ++i) {
    MotionPrimitive p;
    EndState e = EndState::with_mask(uniform3(rng, -2, 2), uniform3(rng, -2, 2),
                                     uniform3(rng, -2, 2), std::uint8_t(1 + i % 7));
    ASSERT_EQ(p.generate(uniform3(rng, -2, 2), uniform3(rng, -2, 2), uniform3(rng, -2, 2), e,
                         0.5 + 2.5 * u(rng)),
              Status::Ok);
    const double T = p.duration();
    const int n = 2000;
    // Speed: exact maximum >= every sample, and close to the densest sample.
    double vs = 0;
    for (int s = 0; s <= n; ++s) vs = std::max(vs, p.velocity(T * s / n).norm());
    const double vmax = max_speed(p);
    ASSERT_GE(vmax, vs * (1 - 1e-9));
    ASSERT_LE(vmax, vs + 1e-3 * (1 + vs));
    // A random half-space and a random box.
    HalfSpace h{uniform3(rng, -2, 2), uniform3(rng, -1, 1)};
    Box b;
    const Vector3 centre = uniform3(rng, -2, 2), half = uniform3(rng, 0.05, 1.5);
    b.lower = centre - half;
    b.upper = centre + half;
    double hmin = std::numeric_limits<double>::infinity();
    bool sample_in_box = false;
    bool all_inside = true;
    double box_dist = std::numeric_limits<double>::infinity();  // L∞ distance to the box
    for (int s = 0; s <= n; ++s) {
      const Vector3 x = p.position(T * s / n);
      hmin = std::min(hmin, h.normal.dot(x - h.point));
      sample_in_box |= b.contains(x);
      all_inside &= (x.array() > b.lower.array()).all() && (x.array() < b.upper.array()).all();
      box_dist = std::min(box_dist, (b.lower - x).cwiseMax(x - b.upper).cwiseMax(0.0).maxCoeff());
    }
    const double hexact = min_half_space_distance(p, h);
    ASSERT_LE(hexact, hmin + 1e-12);
    double speed_bound = max_speed(p) * T / n;  // positions move at most this between samples
    ASSERT_GE(hexact, hmin - h.normal.norm() * speed_bound);
    stays_in_half_space(p, h) ? ++hs_in : ++hs_out;
    const bool free = avoids_box(p, b);
    if (sample_in_box) {
      ASSERT_FALSE(free) << "case " << i;
    }
    if (!free) {
      ASSERT_LE(box_dist, speed_bound + 1e-8) << "case " << i;
    }
    free ? ++box_free : ++box_hits;
    const bool in = stays_inside_box(p, b);
    if (in) {
      ASSERT_TRUE(all_inside) << "case " << i;
    }
    inside += in;
  }
  EXPECT_GT(box_hits, 1000);
  EXPECT_GT(box_free, 1000);
  EXPECT_GT(hs_in, 1000);
  EXPECT_GT(hs_out, 1000);
  EXPECT_GT(inside, 20);
}

TEST(PrimitiveFeasibility, GrazingContactCounts) {
  // A rest-to-rest primitive along x touching the face y = 0 of a box, and a floor touched at
  // its lowest point: both count as violations.
  MotionPrimitive p;
  ASSERT_EQ(p.generate(Vector3(0, 0, 1), Vector3::Zero(), Vector3::Zero(),
                       EndState::full(Vector3(2, 0, 1), Vector3::Zero(), Vector3::Zero()), 1.0),
            Status::Ok);
  EXPECT_FALSE(avoids_box(p, Box{Vector3(0.5, 0.0, 0.0), Vector3(1.5, 1.0, 2.0)}));
  EXPECT_TRUE(avoids_box(p, Box{Vector3(0.5, 1e-6, 0.0), Vector3(1.5, 1.0, 2.0)}));
  EXPECT_FALSE(stays_in_half_space(p, floor_plane(1.0)));
  EXPECT_TRUE(stays_in_half_space(p, floor_plane(1.0 - 1e-9)));
  EXPECT_FALSE(stays_inside_box(p, Box{Vector3(0, -1, 0), Vector3(2, 1, 2)}));  // ends on faces
  EXPECT_TRUE(stays_inside_box(p, Box{Vector3(-0.1, -1, 0), Vector3(2.1, 1, 2)}));
  Environment env;
  env.half_spaces.push_back(floor_plane(0.0));
  env.obstacles.push_back(Box{Vector3(0.9, -0.1, 0.9), Vector3(1.1, 0.1, 1.1)});
  EXPECT_EQ(check_collision(p, env), CollisionVerdict::Obstacle);
  env.has_arena = true;
  env.arena = Box{Vector3(-1, -1, 0), Vector3(1.5, 1, 2)};
  EXPECT_EQ(check_collision(p, env), CollisionVerdict::Arena);
  env.half_spaces.push_back(floor_plane(1.2));
  EXPECT_EQ(check_collision(p, env), CollisionVerdict::HalfSpace);
  // Validation of the environment names the element.
  Environment bad;
  bad.obstacles.push_back(Box{Vector3(1, 0, 0), Vector3(0, 1, 1)});
  try {
    bad.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "Environment.obstacles[0]");
  }
  Environment bad2;
  bad2.half_spaces.push_back(HalfSpace{Vector3::Zero(), Vector3::Zero()});
  EXPECT_THROW(bad2.validate(), InvalidArgument);
}

TEST(PrimitiveFeasibility, ChecksAllocateNothing) {
  const FeasibilityChecker checker(demo_vehicle());
  std::mt19937_64 rng(1);
  std::vector<MotionPrimitive> ps(200);
  for (auto& p : ps) {
    p.generate(uniform3(rng, -2, 2) + Vector3(0, 0, 2), uniform3(rng, -2, 2), uniform3(rng, -2, 2),
               EndState::full(uniform3(rng, -2, 2) + Vector3(0, 0, 2), uniform3(rng, -2, 2),
                              uniform3(rng, -2, 2)),
               1.5);
  }
  Environment env;
  env.half_spaces.push_back(floor_plane());
  env.obstacles.push_back(Box{Vector3(-0.5, -0.5, 1), Vector3(0.5, 0.5, 2)});
  int n = 0;
  test::AllocationCounter counter;
  for (const auto& p : ps) {
    n += checker.check_input(p) == InputFeasibility::Feasible;
    n += checker.check_velocity(p);
    n += check_collision(p, env) == CollisionVerdict::Free;
    n += stays_inside_box(p, env.obstacles[0]);
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(n, 0);
}

// The first 100 000 instances of the primitive benchmark (../shared/bench/README.md §2:
// std::mt19937_64(1), u = (x >> 11)·2⁻⁵³, draws in the listed order) in modes A, B and C:
// the verdict histogram and the summed cost must be those of the implementation before the
// speed work of issue 18 (one write of the members per generate(), the input test's axes in
// four lanes without branches), which were recorded with it. A changed bound or a reordered
// test changes a count; a changed closed form changes the cost sum.
TEST(PrimitiveFeasibility, BenchmarkWorkloadVerdictsUnchanged) {
  Vehicle vehicle;
  vehicle.f_min = 5;
  vehicle.f_max = 30;
  vehicle.omega_max = 20;
  vehicle.gravity = Vector3(0, 0, -9.81);
  const FeasibilityChecker checker(vehicle, 0.02);
  struct Expected {
    std::uint8_t mask;
    long verdicts[5];  // feasible, thrust high, thrust low, rates, indeterminable
    double cost_sum;
  };
  const Expected expected[] = {
      {fix::all, {94033, 15, 2660, 1354, 1938}, 69475084.488499463},
      {fix::position | fix::velocity, {96837, 406, 2277, 43, 437}, 31168747.016568102},
      {fix::position, {99441, 0, 546, 0, 13}, 3115542.2497677491},
  };
  for (const Expected& e : expected) {
    std::mt19937_64 rng(1);
    auto u = [&](double lo, double hi) {
      return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
    };
    long verdicts[5] = {0, 0, 0, 0, 0};
    double cost_sum = 0.0;
    MotionPrimitive p;
    for (long i = 0; i < 100000; ++i) {
      Vector3 p0, v0, a0, pf, vf, af;
      p0[0] = u(-2, 2);
      p0[1] = u(-2, 2);
      p0[2] = u(1, 3);
      for (int k = 0; k < 3; ++k) v0[k] = u(-2, 2);
      for (int k = 0; k < 3; ++k) a0[k] = u(-2, 2);
      pf[0] = u(-2, 2);
      pf[1] = u(-2, 2);
      pf[2] = u(1, 3);
      for (int k = 0; k < 3; ++k) vf[k] = u(-2, 2);
      for (int k = 0; k < 3; ++k) af[k] = u(-2, 2);
      const double T = u(1, 3);
      ASSERT_EQ(p.generate(p0, v0, a0, EndState::with_mask(pf, vf, af, e.mask), T), Status::Ok);
      ++verdicts[static_cast<int>(checker.check_input(p))];
      cost_sum += p.cost();
    }
    for (int v = 0; v < 5; ++v) {
      EXPECT_EQ(verdicts[v], e.verdicts[v])
          << "mask " << int(e.mask) << ", verdict " << to_string(static_cast<InputFeasibility>(v));
    }
    EXPECT_NEAR(cost_sum, e.cost_sum, 1e-12 * e.cost_sum) << "mask " << int(e.mask);
  }
}
