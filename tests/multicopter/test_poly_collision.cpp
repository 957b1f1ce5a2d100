// Certified half-space and box checks of piecewise polynomials against dense sampling.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "support/alloc_counter.hpp"
#include "trackmpc/core.hpp"
#include "trackmpc/multicopter.hpp"

using namespace trackmpc;
using namespace trackmpc::multicopter;

namespace {

PiecewisePolynomial random_trajectory(std::mt19937_64& rng, int s, int M) {
  std::uniform_real_distribution<double> u(-2.0, 2.0), ut(0.5, 1.5);
  Eigen::Matrix3Xd q(3, M + 1);
  q.col(0).setZero();
  for (int j = 1; j <= M; ++j) q.col(j) = q.col(j - 1) + Vector3(u(rng), u(rng), u(rng));
  Vector T(M);
  for (int i = 0; i < M; ++i) T(i) = ut(rng);
  WaypointSolver solver(s, M);
  EXPECT_EQ(solver.solve(q, T), Status::Ok);
  return solver.trajectory();
}

constexpr int kDense = 20000;

}  // namespace

TEST(PolyCollision, HalfSpaceAgainstDenseSampling) {
  std::mt19937_64 rng(31);
  std::normal_distribution<double> n01;
  for (int trial = 0; trial < 60; ++trial) {
    const PiecewisePolynomial tr = random_trajectory(rng, 3 + trial % 2, 3 + trial % 5);
    Vector3 nrm(n01(rng), n01(rng), n01(rng));
    nrm.normalize();
    double max_val = -std::numeric_limits<double>::infinity();
    for (int k = 0; k <= kDense; ++k) {
      max_val = std::max(max_val, nrm.dot(tr.evaluate(tr.total_duration() * k / kDense)));
    }
    // Sampling underestimates the maximum by at most ~speed·spacing²-ish; 1e-3 is ample.
    const CollisionResult clear = check_half_space(tr, nrm, max_val + 1e-3);
    EXPECT_EQ(clear.status, Status::Ok);
    EXPECT_TRUE(clear.free) << trial;
    EXPECT_FALSE(clear.violation_found);
    const CollisionResult hit = check_half_space(tr, nrm, max_val - 1e-3);
    EXPECT_FALSE(hit.free);
    ASSERT_TRUE(hit.violation_found) << trial;
    EXPECT_GT(nrm.dot(tr.evaluate(hit.time)), max_val - 1e-3 - 1e-12);
  }
}

TEST(PolyCollision, InsideBoxAgainstDenseSampling) {
  std::mt19937_64 rng(32);
  for (int trial = 0; trial < 30; ++trial) {
    const PiecewisePolynomial tr = random_trajectory(rng, 4, 4);
    Vector3 lo = Vector3::Constant(1e9), hi = Vector3::Constant(-1e9);
    for (int k = 0; k <= kDense; ++k) {
      const Vector3 p = tr.evaluate(tr.total_duration() * k / kDense);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    EXPECT_TRUE(check_inside_box(tr, lo.array() - 1e-3, hi.array() + 1e-3).free);
    Vector3 shrunk = hi.array() + 1e-3;
    shrunk(trial % 3) -= 1e-2;
    const CollisionResult r = check_inside_box(tr, lo.array() - 1e-3, shrunk);
    ASSERT_TRUE(r.violation_found);
    EXPECT_GT(tr.evaluate(r.time)(trial % 3), shrunk(trial % 3));
  }
}

TEST(PolyCollision, ObstacleBoxAgainstDenseSampling) {
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> u(-3.0, 3.0), w(0.2, 1.5);
  int decided_free = 0, decided_hit = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const PiecewisePolynomial tr = random_trajectory(rng, 3, 5);
    for (int b = 0; b < 10; ++b) {
      const Vector3 c = tr.evaluate(tr.total_duration() * (b + 0.5) / 10.0) +
                        Vector3(u(rng), u(rng), u(rng)) * 0.5;
      const Vector3 half(w(rng), w(rng), w(rng));
      const Vector3 lo = c - half, hi = c + half;
      // L∞ separation (> 0 outside, < 0 inside); 1-Lipschitz in p.
      double sep = std::numeric_limits<double>::infinity();
      for (int k = 0; k <= kDense; ++k) {
        const Vector3 p = tr.evaluate(tr.total_duration() * k / kDense);
        sep = std::min(sep, ((lo - p).cwiseMax(p - hi)).maxCoeff());
      }
      const CollisionResult r = check_outside_box(tr, lo, hi);
      ASSERT_EQ(r.status, Status::Ok);
      if (sep > 2e-3) {
        EXPECT_TRUE(r.free) << trial << " " << b;
        ++decided_free;
      } else if (sep < -2e-3) {
        EXPECT_FALSE(r.free);
        ASSERT_TRUE(r.violation_found);
        const Vector3 p = tr.evaluate(r.time);
        EXPECT_TRUE((p.array() >= lo.array() - 1e-12).all() &&
                    (p.array() <= hi.array() + 1e-12).all());
        ++decided_hit;
      }
    }
  }
  EXPECT_GT(decided_free, 20);
  EXPECT_GT(decided_hit, 20);
}

TEST(PolyCollision, FloorWithTangencyAndBadInput) {
  // z(t) of a single rest-to-rest min-jerk segment from z = 1 down to z = 0: it touches the
  // floor z = 0 only at the end (tangentially: velocity zero). Touching is not certified free.
  Eigen::Matrix3Xd q(3, 2);
  q << 0, 1, 0, 0, 1, 0;
  WaypointSolver solver(3, 1);
  ASSERT_EQ(solver.solve(q, Vector::Ones(1)), Status::Ok);
  const auto& tr = solver.trajectory();
  const Vector3 down(0, 0, -1);                          // −z ≤ offset  ⇔  z ≥ −offset
  EXPECT_TRUE(check_half_space(tr, down, 0.01).free);    // z ≥ −0.01
  EXPECT_FALSE(check_half_space(tr, down, -0.01).free);  // z ≥ 0.01 fails at the end
  EXPECT_TRUE(check_half_space(tr, down, -0.01).violation_found);
  const CollisionResult touch = check_half_space(tr, down, 0.0);  // z ≥ 0, touching at t = 1
  EXPECT_EQ(touch.status, Status::Ok);
  EXPECT_FALSE(touch.violation_found);  // z(1) = 0 exactly does not violate ...
  // ... and is free or grazing, never a false violation.
  EXPECT_EQ(check_half_space(tr, Vector3::Zero(), 0.0).status, Status::InvalidInput);
  EXPECT_EQ(check_half_space(tr, down, std::nan("")).status, Status::InvalidInput);
  EXPECT_EQ(check_outside_box(tr, Vector3(1, 1, 1), Vector3(0, 0, 0)).status, Status::InvalidInput);
  EXPECT_EQ(check_inside_box(PiecewisePolynomial(), Vector3::Zero(), Vector3::Ones()).status,
            Status::InvalidInput);
  // Real-time safe.
  test::AllocationCounter counter;
  for (int k = 0; k < 20; ++k) {
    check_half_space(tr, down, 0.01 * k);
    check_outside_box(tr, Vector3(0.2, -1, 0.2), Vector3(0.4, 1, 0.4));
    check_inside_box(tr, Vector3::Constant(-1), Vector3::Constant(2));
  }
  EXPECT_EQ(counter.count(), 0u);
}

TEST(PolyCollision, PrimitiveLayerTypesGiveTheSameVerdicts) {
  std::mt19937_64 rng(34);
  for (int trial = 0; trial < 10; ++trial) {
    const PiecewisePolynomial tr = random_trajectory(rng, 4, 3);
    const HalfSpace floor = floor_plane(-1.0);  // z > −1
    const CollisionResult a = check_half_space(tr, floor);
    const CollisionResult b = check_half_space(tr, Vector3(0, 0, -1), 1.0);
    EXPECT_EQ(a.free, b.free);
    EXPECT_EQ(a.violation_found, b.violation_found);
    const Box box{tr.evaluate(0.5 * tr.total_duration()) - Vector3::Constant(0.3),
                  tr.evaluate(0.5 * tr.total_duration()) + Vector3::Constant(0.3)};
    const CollisionResult o = check_outside_box(tr, box);
    EXPECT_TRUE(o.violation_found);  // the box is centred on a point of the curve
    EXPECT_TRUE(box.contains(tr.evaluate(o.time)));
    EXPECT_FALSE(check_inside_box(tr, box).free);
  }
}
