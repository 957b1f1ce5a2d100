// The outer (translational) loop's design and the PX4-style PID baseline (outer_loop.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/multicopter/flatness.hpp"
#include "trackmpc/multicopter/outer_loop.hpp"
#include "trackmpc/sets/polyhedron.hpp"

using namespace trackmpc;
using multicopter::TranslationalSettings;

namespace {

multicopter::Vehicle vehicle() {
  multicopter::Vehicle v;
  v.f_min = 1.0;
  v.f_max = 28.0;
  v.omega_max = 6.0;
  return v;
}

bool inside(const mpc::Constraints& c, const Vector& x, const Vector& u, double tol = 1e-12) {
  if (((x - c.x_max).array() > tol).any() || ((c.x_min - x).array() > tol).any()) return false;
  if (((u - c.u_max).array() > tol).any() || ((c.u_min - u).array() > tol).any()) return false;
  return ((c.H_x * x + c.H_u * u - c.h).array() <= tol).all();
}

}  // namespace

TEST(TranslationalDesign, ModelIsTheExactTripleIntegrator) {
  const auto d = multicopter::translational_design(vehicle());
  const double Ts = 0.02;
  // A constant jerk j over T_s moves (p, v, a) exactly by the polynomial's Taylor terms.
  Vector x(9), u(3);
  x << 1, 2, 3, 0.5, -0.2, 0.1, 0.3, 0.0, -0.4;
  u << 2.0, -1.0, 0.5;
  const Vector xn = d.model.A() * x + d.model.B() * u;
  for (int i = 0; i < 3; ++i) {
    const double p = x(i), v = x(3 + i), a = x(6 + i), j = u(i);
    EXPECT_NEAR(xn(i), p + v * Ts + a * Ts * Ts / 2 + j * Ts * Ts * Ts / 6, 1e-15);
    EXPECT_NEAR(xn(3 + i), v + a * Ts + j * Ts * Ts / 2, 1e-15);
    EXPECT_NEAR(xn(6 + i), a + j * Ts, 1e-15);
  }
  // The disturbance enters like a constant acceleration.
  EXPECT_NEAR(d.disturbance.Bd(0, 0), Ts * Ts / 2, 1e-15);
  EXPECT_NEAR(d.disturbance.Bd(3, 0), Ts, 1e-15);
  EXPECT_EQ(d.disturbance.Bd.row(6).norm(), 0.0);
}

// Every (x, u) in Z is flown within the thrust, tilt and body-rate limits: sample Z (rejection
// from its bounding box) and evaluate the flatness map.
TEST(TranslationalDesign, EveryAdmissiblePointRespectsTheVehicleLimits) {
  const multicopter::Vehicle veh = vehicle();
  TranslationalSettings s;
  s.cone_facets = 6;
  const auto d = multicopter::translational_design(veh, s);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double g = 9.81;
  int tested = 0;
  double worst_tilt = 0.0, worst_rate = 0.0, lo = 1e9, hi = 0.0;
  for (int trial = 0; trial < 200000 && tested < 20000; ++trial) {
    Vector x = Vector::Zero(9), u(3);
    for (int i = 6; i < 9; ++i) {
      x(i) = d.constraints.x_min(i) + unit(rng) * (d.constraints.x_max(i) - d.constraints.x_min(i));
    }
    for (int i = 0; i < 3; ++i) {
      u(i) = d.constraints.u_min(i) + unit(rng) * (d.constraints.u_max(i) - d.constraints.u_min(i));
    }
    if (!inside(d.constraints, x, u)) continue;
    // The cone rows hold for the acceleration at the end of the sample, a⁺ = a + T_s j, which
    // is a state of the next stage (inside the box too).
    const Vector3 a_next = x.segment<3>(6) + d.model.sample_time() * u;
    if (((a_next - d.constraints.x_max.segment<3>(6)).array() > 0.0).any() ||
        ((d.constraints.x_min.segment<3>(6) - a_next).array() > 0.0).any()) {
      continue;
    }
    ++tested;
    multicopter::FlatOutput out;
    out.acceleration = a_next;
    out.jerk = u;
    multicopter::FlatState st;
    ASSERT_EQ(multicopter::flat_state(out, veh, st), Status::Ok);
    const double tilt = std::acos(st.rotation(2, 2));
    worst_tilt = std::max(worst_tilt, tilt);
    worst_rate = std::max(worst_rate, std::hypot(st.body_rates(0), st.body_rates(1)));
    lo = std::min(lo, st.thrust);
    hi = std::max(hi, st.thrust);
  }
  ASSERT_GT(tested, 1000);
  EXPECT_LE(worst_tilt, s.tilt_max + 1e-12);
  EXPECT_LE(worst_rate, s.body_rate_fraction * veh.omega_max + 1e-12);
  EXPECT_GE(lo, d.thrust_low - 1e-12);
  EXPECT_LE(hi, d.thrust_high + 1e-12);
  // The inner approximation is not vacuous: hover is inside and the tilt reaches near the limit.
  EXPECT_GT(worst_tilt, 0.8 * s.tilt_max);
  EXPECT_LT(lo, g);
}

TEST(TranslationalDesign, RejectsLimitsThatLeaveNoRoom) {
  multicopter::Vehicle weak = vehicle();
  weak.f_max = 10.0;  // 0.8 · 10 · cos 0.6 < g: cannot hover tilted
  try {
    multicopter::translational_design(weak);
    FAIL() << "expected an error";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "settings.thrust_fraction");
  }
  TranslationalSettings s;
  s.tilt_max = 2.0;
  EXPECT_THROW(multicopter::translational_design(vehicle(), s), InvalidArgument);
  s = TranslationalSettings{};
  s.cone_facets = 2;
  EXPECT_THROW(multicopter::translational_design(vehicle(), s), InvalidArgument);
  s = TranslationalSettings{};
  s.position_min = Vector3(1, 0, 0);
  s.position_max = Vector3(0, 1, 1);
  EXPECT_THROW(multicopter::translational_design(vehicle(), s), InvalidArgument);
}

// Z_f of the terminal set: Z with its tilt polygon replaced by the largest inscribed regular
// K_f-gon of the two orientations: Z_f ⊆ Z, and it touches Z's polygon (not needlessly small).
TEST(TranslationalDesign, TheTerminalTiltPolygonIsInscribedInTheStagePolygon) {
  const multicopter::Vehicle veh = vehicle();
  for (const int K_f : {3, 4, 6, 8}) {
    SCOPED_TRACE(K_f);
    TranslationalSettings s;
    s.terminal_cone_facets = K_f;
    const auto d = multicopter::translational_design(veh, s);
    const mpc::Constraints& zf = d.terminal_constraints;
    ASSERT_EQ(zf.h.size(), K_f);
    EXPECT_EQ(zf.x_min, d.constraints.x_min);
    EXPECT_EQ(zf.u_max, d.constraints.u_max);
    Matrix Hf, Hz;
    Vector hf, hz;
    zf.stacked(Hf, hf);
    d.constraints.stacked(Hz, hz);
    const sets::Polyhedron Pf(Hf, hf), Pz(Hz, hz);
    EXPECT_TRUE(Pf.is_subset_of(Pz));
    // The tightest tilt row of Z over Z_f: active (to LP tolerance).
    double tightest = -1e9;
    const Index first_tilt = Hz.rows() - d.constraints.h.size();
    for (Index i = first_tilt; i < Hz.rows(); ++i) {
      tightest = std::max(tightest, Pf.support(Hz.row(i).transpose()) - hz(i));
    }
    EXPECT_NEAR(tightest, 0.0, 1e-6);
  }
  TranslationalSettings s;
  EXPECT_EQ(s.terminal_cone_facets, 6);
  s.terminal_cone_facets = 0;
  EXPECT_EQ(multicopter::translational_design(veh, s).terminal_constraints.x_min.size(), 0);
  s.terminal_cone_facets = 2;
  try {
    multicopter::translational_design(veh, s);
    FAIL() << "expected an error";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "settings.terminal_cone_facets");
  }
}

// The PID on the outer model itself (a perfect inner loop): it reaches a set-point, and its
// velocity integrator removes the offset of a constant acceleration disturbance.
TEST(PositionPid, ReachesASetPointAndRejectsAConstantDisturbance) {
  const auto d = multicopter::translational_design(vehicle());
  multicopter::PositionPidSettings s;
  s.thrust_low = d.thrust_low;
  s.thrust_high = d.thrust_high;
  s.jerk_max = d.jerk_max;
  multicopter::PositionPid pid(s);
  Vector x = Vector::Zero(9);
  Matrix r = Matrix::Zero(9, 1);
  r.col(0).head<3>() = Vector3(2.0, -1.0, 1.5);
  Vector dist(3);
  dist << 0.5, -0.3, 0.8;  // m/s², e.g. wind force over mass
  double max_rate_violation = 0.0;
  for (int k = 0; k < 2500; ++k) {  // 50 s
    const mpc::ControlResult& res = pid.control(x, r);
    ASSERT_EQ(res.status, Status::Ok);
    max_rate_violation = std::max(max_rate_violation, res.u.cwiseAbs().maxCoeff() - d.jerk_max);
    x = d.model.A() * x + d.model.B() * res.u + d.disturbance.Bd * dist;
  }
  EXPECT_LE(max_rate_violation, 1e-12);
  EXPECT_LT((x.head<3>() - r.col(0).head<3>()).norm(), 1e-3);
  EXPECT_LT(x.segment<3>(3).norm(), 1e-3);
  // In steady state the commanded acceleration cancels the disturbance.
  EXPECT_LT((x.segment<3>(6) + dist).norm(), 1e-3);
}

TEST(PositionPid, ControlIsAllocationFreeAndRejectsBadInput) {
  multicopter::PositionPid pid;
  Vector x = Vector::Zero(9);
  Matrix r = Matrix::Zero(9, 1);
  r(0, 0) = 1.0;
  {
    test::AllocationCounter count;
    for (int k = 0; k < 100; ++k) pid.control(x, r);
    EXPECT_EQ(count.count(), 0u);
  }
  x(2) = std::nan("");
  {
    test::AllocationCounter count;
    EXPECT_EQ(pid.control(x, r).status, Status::InvalidInput);
    EXPECT_EQ(count.count(), 0u);
  }
  EXPECT_EQ(pid.result().u.norm(), 0.0);
  multicopter::PositionPidSettings bad;
  bad.velocity_gain = Vector3(1.0, -1.0, 1.0);
  try {
    multicopter::PositionPid p(bad);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "settings.velocity_gain");
  }
}
