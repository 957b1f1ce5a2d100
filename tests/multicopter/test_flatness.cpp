// Differential flatness (theory.md F.2, G12): body rates, exact yaw rate and angular
// accelerations against finite differences of the rotation R(t); singular cases; no allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "support/alloc_counter.hpp"
#include "trackmpc/core.hpp"
#include "trackmpc/multicopter.hpp"

using namespace trackmpc;
using namespace trackmpc::multicopter;

namespace {

Vector3 vee(const Matrix3& S) {
  return Vector3(S(2, 1), S(0, 2), S(1, 0));
}

// Body rates and angular accelerations of R(t) at t = 0 by five-point differences:
// RᵀṘ = [ω]×, RᵀR̈ = [ω]×² + [ω̇]× (the first term symmetric, the second antisymmetric).
void finite_difference_rates(const std::function<Matrix3(double)>& R, double h, Vector3& omega,
                             Vector3& omega_dot) {
  const Matrix3 Rm2 = R(-2 * h), Rm1 = R(-h), R0 = R(0), Rp1 = R(h), Rp2 = R(2 * h);
  const Matrix3 Rd = (-Rp2 + 8 * Rp1 - 8 * Rm1 + Rm2) / (12 * h);
  const Matrix3 Rdd = (-Rp2 + 16 * Rp1 - 30 * R0 + 16 * Rm1 - Rm2) / (12 * h * h);
  const Matrix3 W = R0.transpose() * Rd;
  omega = vee(0.5 * (W - W.transpose()));
  const Matrix3 A = R0.transpose() * Rdd;
  omega_dot = vee(0.5 * (A - A.transpose()));
}

// A flat output whose derivatives are those of a quartic position and quadratic yaw about t.
FlatOutput taylor(const FlatOutput& f0, double t) {
  FlatOutput f = f0;
  f.position = f0.position + f0.velocity * t + f0.acceleration * t * t / 2 +
               f0.jerk * t * t * t / 6 + f0.snap * t * t * t * t / 24;
  f.velocity = f0.velocity + f0.acceleration * t + f0.jerk * t * t / 2 + f0.snap * t * t * t / 6;
  f.acceleration = f0.acceleration + f0.jerk * t + f0.snap * t * t / 2;
  f.jerk = f0.jerk + f0.snap * t;
  f.yaw = f0.yaw + f0.yaw_rate * t + f0.yaw_acceleration * t * t / 2;
  f.yaw_rate = f0.yaw_rate + f0.yaw_acceleration * t;
  return f;
}

// A smooth 3-D trajectory with yaw (sinusoids), all derivatives analytic.
FlatOutput wavy(double t) {
  FlatOutput f;
  const double a = 1.5, w1 = 1.3, b = 1.0, w2 = 0.9, c = 0.6, w3 = 1.7, ya = 0.8, w4 = 1.1,
               yb = 0.4;
  f.position = Vector3(a * std::sin(w1 * t), b * std::cos(w2 * t), 2 + c * std::sin(w3 * t));
  f.velocity =
      Vector3(a * w1 * std::cos(w1 * t), -b * w2 * std::sin(w2 * t), c * w3 * std::cos(w3 * t));
  f.acceleration = Vector3(-a * w1 * w1 * std::sin(w1 * t), -b * w2 * w2 * std::cos(w2 * t),
                           -c * w3 * w3 * std::sin(w3 * t));
  f.jerk = Vector3(-a * std::pow(w1, 3) * std::cos(w1 * t), b * std::pow(w2, 3) * std::sin(w2 * t),
                   -c * std::pow(w3, 3) * std::cos(w3 * t));
  f.snap = Vector3(a * std::pow(w1, 4) * std::sin(w1 * t), b * std::pow(w2, 4) * std::cos(w2 * t),
                   c * std::pow(w3, 4) * std::sin(w3 * t));
  f.yaw = ya * std::sin(w4 * t) + yb * t;
  f.yaw_rate = ya * w4 * std::cos(w4 * t) + yb;
  f.yaw_acceleration = -ya * w4 * w4 * std::sin(w4 * t);
  return f;
}

Vehicle test_vehicle() {
  Vehicle v;
  v.mass = 0.8;
  v.inertia << 0.007, 0.0002, -0.0001, 0.0002, 0.008, 0.0003, -0.0001, 0.0003, 0.012;
  return v;
}

}  // namespace

TEST(Flatness, G12RandomStatesMatchFiniteDifferencesOfR) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vehicle veh = test_vehicle();
  int checked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    FlatOutput f0;
    f0.position = Vector3(u(rng), u(rng), u(rng));
    f0.velocity = 2 * Vector3(u(rng), u(rng), u(rng));
    f0.acceleration = 6 * Vector3(u(rng), u(rng), u(rng));
    f0.jerk = 10 * Vector3(u(rng), u(rng), u(rng));
    f0.snap = 30 * Vector3(u(rng), u(rng), u(rng));
    f0.yaw = 3.14 * u(rng);
    f0.yaw_rate = 2 * u(rng);
    f0.yaw_acceleration = 4 * u(rng);
    FlatState st;
    ASSERT_EQ(flat_state(f0, veh, st), Status::Ok);
    auto R = [&](double t) {
      FlatState s;
      EXPECT_EQ(flat_state(taylor(f0, t), veh, s), Status::Ok);
      return s.rotation;
    };
    Vector3 w_fd, wd_fd;
    finite_difference_rates(R, 1e-3, w_fd, wd_fd);
    EXPECT_LT((st.body_rates - w_fd).norm(), 1e-8 * (1 + w_fd.norm())) << trial;
    EXPECT_LT((st.angular_acceleration - wd_fd).norm(), 1e-8 * (1 + wd_fd.norm())) << trial;
    // The attitude itself: f R e3 = r̈ − g, R orthonormal, y_B ⊥ x_C (the heading constraint).
    const Matrix3& Rb = st.rotation;
    EXPECT_LT((Rb.transpose() * Rb - Matrix3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(Rb.determinant(), 1.0, 1e-12);
    EXPECT_LT((st.thrust * Rb.col(2) + veh.gravity - f0.acceleration).norm(), 1e-12);
    EXPECT_NEAR(Rb.col(1).dot(Vector3(std::cos(f0.yaw), std::sin(f0.yaw), 0)), 0.0, 1e-12);
    EXPECT_LT((st.quaternion.toRotationMatrix() - Rb).norm(), 1e-12);
    EXPECT_NEAR(st.thrust_newton, veh.mass * st.thrust, 1e-12);
    EXPECT_NEAR(st.thrust_rate, Rb.col(2).dot(f0.jerk), 1e-12);
    // Euler's equation, written out independently.
    const Matrix3& J = veh.inertia;
    const Vector3 w = st.body_rates, wd = st.angular_acceleration;
    const Vector3 tau(J.row(0).dot(wd) + w(1) * J.row(2).dot(w) - w(2) * J.row(1).dot(w),
                      J.row(1).dot(wd) + w(2) * J.row(0).dot(w) - w(0) * J.row(2).dot(w),
                      J.row(2).dot(wd) + w(0) * J.row(1).dot(w) - w(1) * J.row(0).dot(w));
    EXPECT_LT((st.torque - tau).norm(), 1e-12);
    ++checked;
  }
  EXPECT_EQ(checked, 300);
}

TEST(Flatness, G12ExactYawRateVersusMellingersSimplifiedOne) {
  const Vehicle veh = test_vehicle();
  double max_err_exact = 0.0, max_err_simplified = 0.0, max_wd_err = 0.0;
  for (int k = 0; k <= 200; ++k) {
    const double t0 = 0.05 * k;
    FlatState st;
    ASSERT_EQ(flat_state(wavy(t0), veh, st), Status::Ok);
    auto R = [&](double dt) {
      FlatState s;
      EXPECT_EQ(flat_state(wavy(t0 + dt), veh, s), Status::Ok);
      return s.rotation;
    };
    Vector3 w_fd, wd_fd;
    finite_difference_rates(R, 1e-3, w_fd, wd_fd);
    max_err_exact = std::max(max_err_exact, std::abs(st.body_rates(2) - w_fd(2)));
    max_err_simplified =
        std::max(max_err_simplified, std::abs(simplified_yaw_rate(wavy(t0), veh) - w_fd(2)));
    max_wd_err = std::max(max_wd_err, (st.angular_acceleration - wd_fd).norm());
  }
  EXPECT_LT(max_err_exact, 1e-8);
  EXPECT_LT(max_wd_err, 1e-8);
  // ψ̇ (z_W·z_B) is off by far more than the finite-difference error on this trajectory.
  EXPECT_GT(max_err_simplified, 1e-2);
}

TEST(Flatness, HoverIsLevelWithZeroRates) {
  const Vehicle veh = test_vehicle();
  FlatOutput f;
  f.position = Vector3(1, 2, 3);
  f.yaw = 0.7;
  FlatState st;
  ASSERT_EQ(flat_state(f, veh, st), Status::Ok);
  EXPECT_NEAR(st.thrust, 9.81, 1e-12);
  EXPECT_NEAR(st.thrust_newton, 0.8 * 9.81, 1e-12);
  EXPECT_LT(st.body_rates.norm(), 1e-15);
  EXPECT_LT(st.torque.norm(), 1e-15);
  EXPECT_NEAR(std::atan2(st.rotation(1, 0), st.rotation(0, 0)), 0.7, 1e-12);
  // A pure yaw rotation at hover: r = ψ̇ exactly, and the simplified formula agrees there.
  f.yaw_rate = 0.9;
  f.yaw_acceleration = -0.3;
  ASSERT_EQ(flat_state(f, veh, st), Status::Ok);
  EXPECT_NEAR(st.body_rates(2), 0.9, 1e-12);
  EXPECT_NEAR(st.angular_acceleration(2), -0.3, 1e-12);
  EXPECT_NEAR(simplified_yaw_rate(f, veh), 0.9, 1e-12);
}

TEST(Flatness, SingularCasesReportSingularNeverNaN) {
  const Vehicle veh = test_vehicle();
  auto all_finite_state = [](const FlatState& s) {
    return std::isfinite(s.thrust) && s.rotation.allFinite() && s.body_rates.allFinite() &&
           s.angular_acceleration.allFinite() && s.torque.allFinite() &&
           s.quaternion.coeffs().allFinite();
  };
  FlatState st;
  // Free fall: r̈ = g, f = 0.
  FlatOutput f;
  f.acceleration = veh.gravity;
  f.jerk = Vector3(1, 2, 3);
  EXPECT_EQ(flat_state(f, veh, st), Status::Singular);
  EXPECT_EQ(st.status, Status::Singular);
  EXPECT_TRUE(all_finite_state(st));
  EXPECT_EQ(st.thrust, 0.0);
  // Nearly free fall, below the threshold.
  f.acceleration = veh.gravity + Vector3(1e-8, 0, 0);
  EXPECT_EQ(flat_state(f, veh, st), Status::Singular);
  EXPECT_TRUE(all_finite_state(st));
  // Thrust axis along the heading x_C = (1, 0, 0): t = (10, 0, 0).
  f.acceleration = Vector3(10, 0, -9.81);
  f.yaw = 0.0;
  EXPECT_EQ(flat_state(f, veh, st), Status::Singular);
  EXPECT_TRUE(all_finite_state(st));
  EXPECT_LT((st.rotation.col(2) - Vector3(1, 0, 0)).norm(), 1e-12);
  // ... and against −x_C.
  f.acceleration = Vector3(0, -4, -9.81);
  f.yaw = M_PI / 2;
  EXPECT_EQ(flat_state(f, veh, st), Status::Singular);
  // Turning the heading away makes it regular again.
  f.yaw = 0.0;
  EXPECT_EQ(flat_state(f, veh, st), Status::Ok);
  // Non-finite input.
  f.snap(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(flat_state(f, veh, st), Status::InvalidInput);
  EXPECT_TRUE(all_finite_state(st));
  f.snap(1) = 0.0;
  f.yaw_rate = std::numeric_limits<double>::infinity();
  EXPECT_EQ(flat_state(f, veh, st), Status::InvalidInput);
}

TEST(Flatness, DoesNotAllocate) {
  const Vehicle veh = test_vehicle();
  FlatState st;
  double sink = 0.0;
  test::AllocationCounter counter;
  for (int k = 0; k < 1000; ++k) {
    flat_state(wavy(0.01 * k), veh, st);
    sink += st.torque.sum() + simplified_yaw_rate(wavy(0.01 * k), veh);
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}
