// A multicopter that flies (sim/flight.hpp): the translational MPC for tracking with the
// offset-free estimator over the nonlinear quadrotor (RotorS Pelican preset) under its inner
// loop, against the PX4-style PID baseline and the standard tracking MPC. Each TEST builds its
// own stack (ctest runs every TEST in its own process); the MPC's set-up (Γ by Gilbert–Tan on
// the 9-state model with the disturbance box) takes tens of seconds, so one TEST per stack.
#include <gtest/gtest.h>

#include <cstdio>

#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/model/riccati.hpp"
#include "trackmpc/multicopter/courses.hpp"
#include "trackmpc/sim/flight.hpp"
#include "trackmpc/sim/flight_reference.hpp"
#include "trackmpc/sim/plant.hpp"

using namespace trackmpc;

namespace {

const multicopter::Airframe kAirframe = multicopter::Airframe::quadrotor_1kg();

Vector hover_at(const Vector3& p) {
  Vector r = Vector::Zero(9);
  r.head<3>() = p;
  return r;
}

sim::FlightMetrics hover_in_wind(sim::FlightStack& stack, const Vector3& wind, Vector3* d_hat) {
  sim::FlightSettings fs;
  fs.duration = 15.0;
  fs.start = Vector3(0.0, 0.0, 1.0);
  fs.vehicle.wind.mean = wind;
  sim::Flight f(kAirframe, stack, mpc::Reference::constant(hover_at(fs.start)), fs);
  f.run();
  if (d_hat != nullptr && f.trace().nd() == 3) {
    *d_hat = f.trace().d_hat.row(f.trace().size() - 1).transpose();
  }
  return f.metrics();
}

sim::FlightMetrics fly_eight(sim::FlightStack& stack, double aggressiveness, double mass_scale,
                             double gusts) {
  multicopter::MinimumSnapSettings ms;
  ms.aggressiveness = aggressiveness;
  const Matrix w = multicopter::figure_eight(Vector3(0.0, 0.0, 1.5), 3.0, 1.5);
  const multicopter::MinimumSnapPlan plan =
      multicopter::minimum_snap_plan(w, stack.design.limits, ms);
  sim::FlightSettings fs;
  fs.duration = plan.trajectory.total_duration() + 2.0;
  fs.start = w.col(0);
  fs.mass_scale = mass_scale;
  if (gusts > 0.0) {
    fs.vehicle.wind.mean = Vector3(2.0, 0.0, 0.0);
    fs.vehicle.wind.gust_stddev = Vector3::Constant(gusts);
  }
  sim::Flight f(kAirframe, stack, sim::flat_reference(plan.trajectory, 0.02, fs.duration), fs);
  f.run();
  return f.metrics();
}

void print(const char* what, const sim::FlightMetrics& m) {
  std::printf(
      "%s: rms %.4f m, max %.4f m, final %.2e m, failed %ld, saturated %.3f s, tilt %.3f rad, "
      "rate %.2f rad/s, solve median %.1f us, max %.1f us\n",
      what, m.rms_position_error, m.max_position_error, m.final_position_error,
      static_cast<long>(m.failed_steps), m.saturated_time, m.max_tilt, m.max_body_rate_xy,
      m.solve_time_median_us, m.solve_time_max_us);
}

}  // namespace

// The MPC for tracking with the disturbance model: offset-free hover in wind, the figure-eight
// on the nominal vehicle and with 20 % mass error, wind and gusts (against the PID baseline),
// a plan twice too fast for the vehicle, ≥ 1000 replans towards a moving goal, and an
// allocation-free real-time step. One stack (one Γ) for all.
TEST(Flight, MpcForTrackingFliesOffsetFreeFeasiblyAndBeatsThePid) {
  sim::FlightControllerSettings cs;
  sim::FlightStack mpc = sim::make_flight_stack(kAirframe, cs);
  cs.kind = sim::FlightControllerKind::Pid;
  sim::FlightStack pid = sim::make_flight_stack(kAirframe, cs);

  // Hover in a constant 3 m/s wind: the estimate converges to the drag acceleration and the
  // position offset to 0 (measured 4.2e-11 m after 15 s).
  Vector3 d_hat = Vector3::Zero();
  const sim::FlightMetrics hover = hover_in_wind(mpc, Vector3(3.0, 0.0, 0.0), &d_hat);
  print("hover, wind 3 m/s", hover);
  EXPECT_EQ(hover.failed_steps, 0);
  EXPECT_LT(hover.final_position_error, 1e-6);
  // Drag 0.16 N/(m/s) · 3 m/s / 1 kg = 0.48 m/s² along x.
  EXPECT_NEAR(d_hat.x(), 0.48, 5e-3);
  EXPECT_LT(hover.rms_disturbance_error, 0.02);

  // Γ at the defaults (docs/flight.md "Terminal ingredients": λ = 0.7, Γ built for the hexagon
  // inscribed in Z's octagon) serves the estimates d̂ of the box |d_i| <= 3 m/s² whose steady
  // state lies in λZ_f: every face centre of the box, lateral |d_xy| <= 3.79 m/s² at d_z = 0,
  // more for d_z < 0 (a heavier vehicle), but not the corners (3, 3, 0) and (3, 3, 3) that
  // Γ of Z at λ = 0.99 (1128 rows) still served.
  {
    const auto& mft = dynamic_cast<const mpc::MpcForTracking&>(*mpc.controller);
    EXPECT_LT(mft.invariant_set().gamma.num_constraints(), 650);  // measured 604
    Vector x = hover_at(Vector3(0.0, 0.0, 1.0));
    for (const Vector3& d : {Vector3(3, 0, 0), Vector3(0, -3, 0), Vector3(0, 0, 3),
                             Vector3(0, 0, -3), Vector3(2.5, 2.5, 0), Vector3(-3, 3, -3)}) {
      x.tail<3>() = -d;  // hovering against d: a = −d
      EXPECT_TRUE(mft.is_feasible(x, d)) << d.transpose();
    }
    for (const Vector3& d : {Vector3(3, 3, 0), Vector3(3, 3, 3)}) {
      x.tail<3>() = -d;
      EXPECT_FALSE(mft.is_feasible(x, d)) << d.transpose();
    }
  }

  // The figure-eight (3 m x 1.5 m, minimum snap at the design's limits) on the nominal
  // vehicle: within 0.35 m everywhere, no rotor saturated, every QP solved.
  const sim::FlightMetrics nominal = fly_eight(mpc, 1.0, 1.0, 0.0);
  const sim::FlightMetrics nominal_pid = fly_eight(pid, 1.0, 1.0, 0.0);
  print("eight, nominal, MPC", nominal);
  print("eight, nominal, PID", nominal_pid);
  EXPECT_EQ(nominal.failed_steps, 0);
  EXPECT_LT(nominal.rms_position_error, 0.15);
  EXPECT_LT(nominal.max_position_error, 0.35);
  EXPECT_EQ(nominal.saturated_time, 0.0);

  // 20 % heavier than the model, 2 m/s wind with 0.5 m/s gusts: the MPC's RMS error beats the
  // baseline's (measured 0.082 vs 0.25 m).
  const sim::FlightMetrics heavy = fly_eight(mpc, 1.0, 1.2, 0.5);
  const sim::FlightMetrics heavy_pid = fly_eight(pid, 1.0, 1.2, 0.5);
  print("eight, mass +20 %, gusts, MPC", heavy);
  print("eight, mass +20 %, gusts, PID", heavy_pid);
  EXPECT_EQ(heavy.failed_steps, 0);
  EXPECT_LT(heavy.rms_position_error, 0.5 * heavy_pid.rms_position_error);
  EXPECT_LT(heavy.max_position_error, heavy_pid.max_position_error);
  EXPECT_EQ(heavy.saturated_time, 0.0);

  // A plan twice as fast as the vehicle can fly: every QP stays feasible (the tracking MPC's
  // own test below counts its infeasible steps on the same plan).
  const sim::FlightMetrics aggressive = fly_eight(mpc, 2.0, 1.0, 0.0);
  print("eight, 2x too fast, MPC for tracking", aggressive);
  EXPECT_EQ(aggressive.failed_steps, 0);
  {
    // The same plan on the outer model itself (a perfect inner loop): Theorem 1's recursive
    // feasibility, whatever the plan asks.
    multicopter::MinimumSnapSettings ms;
    ms.aggressiveness = 2.0;
    const Matrix w = multicopter::figure_eight(Vector3(0.0, 0.0, 1.5), 3.0, 1.5);
    const auto plan = multicopter::minimum_snap_plan(w, mpc.design.limits, ms);
    Vector x0 = Vector::Zero(9);
    x0.head<3>() = w.col(0);
    sim::LtiPlant model_plant(mpc.design.model, x0);
    sim::ClosedLoopSettings ls;
    ls.sample_time = 0.02;
    ls.steps = static_cast<Index>((plan.trajectory.total_duration() + 2.0) / 0.02);
    sim::ClosedLoop loop(model_plant, *mpc.controller,
                         sim::flat_reference(plan.trajectory, 0.02, ls.steps * 0.02), ls);
    loop.run();
    EXPECT_EQ(loop.trace().failed_steps(), 0);
  }

  // Replanning at 50 Hz towards a goal circling at 1.2 m/s (radius 3 m), in wind and gusts:
  // 1250 replans, 0 infeasible MPC steps.
  multicopter::ReplannerSettings rs;
  rs.max_duration = 4.0;
  multicopter::Replanner replanner(mpc.design.limits, multicopter::Environment{}, rs);
  sim::ReplanningReference source(
      replanner, sim::MovingGoal::circle(Vector3(0.0, 0.0, 1.5), 3.0, 0.4), Vector3(0.0, 0.0, 1.5));
  sim::FlightSettings fs;
  fs.duration = 25.0;
  fs.start = Vector3(0.0, 0.0, 1.5);
  fs.vehicle.wind.mean = Vector3(2.0, 0.0, 0.0);
  fs.vehicle.wind.gust_stddev = Vector3::Constant(0.5);
  sim::Flight chase(kAirframe, mpc, source, fs);
  chase.run();
  const sim::FlightMetrics replan = chase.metrics();
  print("replanning towards a moving goal", replan);
  EXPECT_GE(source.replans(), 1000);
  EXPECT_EQ(replan.failed_steps, 0);
  EXPECT_LT(replan.max_position_error, 0.1);  // to the replanned reference

  // ≥ 1000 replans towards a goal that jumps every second to a random point of a 6 × 6 × 2 m
  // box (seeded), each replan from the plan's own state: 0 infeasible MPC steps.
  sim::ReplanningReference jumping(
      replanner,
      sim::MovingGoal::random_jumps(Vector3(0.0, 0.0, 2.0), Vector3(3.0, 3.0, 1.0), 1.0, 30, 11),
      Vector3(0.0, 0.0, 2.0));
  fs.start = Vector3(0.0, 0.0, 2.0);
  sim::Flight jumps(kAirframe, mpc, jumping, fs);
  jumps.run();
  const sim::FlightMetrics jm = jumps.metrics();
  print("replanning towards random goal jumps", jm);
  std::printf("  %ld replans, %ld fallbacks, %ld unflyable\n", static_cast<long>(jumping.replans()),
              static_cast<long>(jumping.fallbacks()), static_cast<long>(jumping.unflyable()));
  EXPECT_GE(jumping.replans(), 1000);
  EXPECT_EQ(jm.failed_steps, 0);

  // The real-time step (estimator + MPC + inner loop: attitude control, mixer, vehicle)
  // allocates nothing.
  sim::FlightSettings quiet;
  quiet.duration = 2.0;
  quiet.start = Vector3(0.0, 0.0, 1.0);
  sim::Flight f(kAirframe, mpc, mpc::Reference::constant(hover_at(Vector3(1.0, 0.5, 1.5))), quiet);
  for (int k = 0; k < 5; ++k) f.step();
  {
    test::AllocationCounter count;
    for (int k = 0; k < 50; ++k) f.step();
    EXPECT_EQ(count.count(), 0u);
  }
}

// Terminal-state coordinates (docs/mpc.md): Auto chooses them for the default flight QP (its
// rows: Γ's 604 then touch 12 variables), and they solve the same QP as the inputs' coordinates:
// fed the same estimates and reference windows over the nominal figure-eight, both controllers
// give the same commands, artificial steady states and costs (to 1e-8), every QP solved.
TEST(Flight, TerminalStateCoordinatesSolveTheSameQpAsTheInputs) {
  sim::FlightControllerSettings cs;
  sim::FlightStack a = sim::make_flight_stack(kAirframe, cs);
  cs.qp_coordinates = mpc::QpCoordinates::Inputs;
  sim::FlightStack b = sim::make_flight_stack(kAirframe, cs, a.invariant_set);
  auto& ma = dynamic_cast<mpc::MpcForTracking&>(*a.controller);
  auto& mb = dynamic_cast<mpc::MpcForTracking&>(*b.controller);
  ASSERT_EQ(ma.qp_coordinates(), mpc::QpCoordinates::TerminalState);
  ASSERT_EQ(mb.qp_coordinates(), mpc::QpCoordinates::Inputs);
  EXPECT_EQ(ma.qp_variables(), mb.qp_variables());

  const Matrix w = multicopter::figure_eight(Vector3(0.0, 0.0, 1.5), 3.0, 1.5);
  const auto plan = multicopter::minimum_snap_plan(w, a.design.limits);
  sim::FlightSettings fs;
  fs.duration = plan.trajectory.total_duration() + 1.0;
  fs.start = w.col(0);
  const mpc::Reference ref = sim::flat_reference(plan.trajectory, 0.02, fs.duration);
  sim::Flight f(kAirframe, a, ref, fs);
  f.run();
  const sim::Trace& tr = f.trace();
  ma.reset();
  Vector x0 = Vector::Zero(9);
  x0.head<3>() = tr.y.row(0).head<3>().transpose();
  a.estimator->reset(x0, Vector::Zero(3));
  Matrix win(9, ma.preview() + 1);
  double du = 0.0, dtheta = 0.0, dcost = 0.0;
  int failed = 0;
  for (Index k = 0; k < tr.size(); ++k) {
    const Vector u_prev = k > 0 ? Vector(tr.u.row(k - 1).transpose()) : Vector::Zero(3);
    a.estimator->update(u_prev, tr.y.row(k).transpose());
    ref.window(tr.time(k), 0.02, win);
    const auto& ra = ma.control(a.estimator->x_hat(), win, a.estimator->d_hat());
    const auto& rb = mb.control(a.estimator->x_hat(), win, a.estimator->d_hat());
    if (!is_success(ra.status) || !is_success(rb.status)) ++failed;
    du = std::max(du, (ra.u - rb.u).cwiseAbs().maxCoeff());
    dtheta = std::max(dtheta, (ra.theta - rb.theta).cwiseAbs().maxCoeff());
    dcost = std::max(dcost, std::abs(ra.cost - rb.cost) / std::max(1.0, std::abs(rb.cost)));
  }
  std::printf("%ld samples: max |du| %.2e, max |dtheta| %.2e, max relative dcost %.2e\n",
              static_cast<long>(tr.size()), du, dtheta, dcost);
  EXPECT_GT(tr.size(), 400);
  EXPECT_EQ(failed, 0);
  EXPECT_LT(du, 1e-8);
  EXPECT_LT(dtheta, 1e-8);
  EXPECT_LT(dcost, 1e-8);
}

// Without the disturbance model the same hover keeps a clear offset (measured 0.0495 m, held
// constant from t ≈ 5 s on; with the model it is 4e-11 m).
TEST(Flight, WithoutTheDisturbanceModelTheHoverKeepsAnOffset) {
  sim::FlightControllerSettings cs;
  cs.disturbance_model = false;
  sim::FlightStack nominal = sim::make_flight_stack(kAirframe, cs);
  const sim::FlightMetrics hover = hover_in_wind(nominal, Vector3(3.0, 0.0, 0.0), nullptr);
  print("hover, wind 3 m/s, no disturbance model", hover);
  EXPECT_EQ(hover.failed_steps, 0);
  EXPECT_GT(hover.final_position_error, 0.02);
  EXPECT_LT(hover.max_position_error - hover.final_position_error, 0.01);  // settled
}

// The standard tracking MPC (terminal set X_f(r)) on the plan twice too fast: it loses
// feasibility (the MPC for tracking above does not).
TEST(Flight, TrackingMpcLosesFeasibilityOnATooAggressivePlan) {
  sim::FlightControllerSettings cs;
  cs.kind = sim::FlightControllerKind::TrackingMpc;
  sim::FlightStack tracking = sim::make_flight_stack(kAirframe, cs);
  const sim::FlightMetrics aggressive = fly_eight(tracking, 2.0, 1.0, 0.0);
  print("eight, 2x too fast, tracking MPC", aggressive);
  EXPECT_GT(aggressive.failed_steps, 10);
}

// The terminal equality x(N) = x_s (no Γ): the QP keeps only the stage rows and stays feasible,
// but at N = 20 (0.4 s) every predicted trajectory must come to rest, so the eight is flown far
// behind the plan (measured RMS 1.56 m against 0.09 m with Γ): not the default.
TEST(Flight, TerminalEqualityDropsGammaButCannotKeepUpWithTheEight) {
  sim::FlightControllerSettings cs;
  cs.terminal = mpc::TerminalKind::Equality;
  sim::FlightStack eq = sim::make_flight_stack(kAirframe, cs);
  EXPECT_EQ(eq.invariant_set, nullptr);
  const auto& mft = dynamic_cast<const mpc::MpcForTracking&>(*eq.controller);
  EXPECT_LT(mft.qp_constraints(), 400);  // measured 369 (with Γ 944)
  Vector3 d_hat = Vector3::Zero();
  const sim::FlightMetrics hover = hover_in_wind(eq, Vector3(3.0, 0.0, 0.0), &d_hat);
  print("hover, wind 3 m/s, terminal equality", hover);
  EXPECT_EQ(hover.failed_steps, 0);
  EXPECT_LT(hover.final_position_error, 1e-6);
  const sim::FlightMetrics eight = fly_eight(eq, 1.0, 1.0, 0.0);
  print("eight, nominal, terminal equality", eight);
  EXPECT_EQ(eight.failed_steps, 0);
  EXPECT_GT(eight.rms_position_error, 0.5);
}

// A faster terminal law K = LQR(Q_f, R_f): P solves the Lyapunov equation of A + BK with the
// stage weights (so V_f decreases by the stage cost) and Γ has fewer rows, but Γ is smaller in
// the velocity directions and the eight is tracked worse (at λ = 0.99 and Z: 505 rows against
// 1128, RMS 0.19 m and max 0.59 m against 0.09 / 0.30 m): an option, not the default.
TEST(Flight, AFasterTerminalLawGivesFewerRowsAndAValidTerminalCost) {
  sim::FlightControllerSettings cs;
  cs.terminal_state_weight = Vector3(1000.0, 10.0, 0.1);
  cs.terminal_input_weight = 0.01;
  sim::FlightStack fast = sim::make_flight_stack(kAirframe, cs);
  const auto& mft = dynamic_cast<const mpc::MpcForTracking&>(*fast.controller);
  const model::LinearModel& m = fast.design.model;
  Vector qf(9), q(9);
  qf << Vector3::Constant(1000.0), Vector3::Constant(10.0), Vector3::Constant(0.1);
  q << Vector3::Constant(10.0), Vector3::Constant(1.0), Vector3::Constant(0.1);
  const Matrix K = model::lqr(m.A(), m.B(), qf.asDiagonal(), 0.01 * Matrix::Identity(3, 3)).K;
  EXPECT_LT((mft.K() - K).norm(), 1e-9 * K.norm());
  const Matrix A_K = m.A() + m.B() * K;
  const Matrix Q = q.asDiagonal(), R = 0.01 * Matrix::Identity(3, 3);
  const Matrix residual = A_K.transpose() * mft.P() * A_K - mft.P() + Q + K.transpose() * R * K;
  EXPECT_LT(residual.norm(), 1e-8 * mft.P().norm());
  EXPECT_LT(mft.invariant_set().gamma.num_constraints(),
            450);  // measured 333; the defaults' Γ: 604
  const sim::FlightMetrics eight = fly_eight(fast, 1.0, 1.0, 0.0);
  print("eight, nominal, terminal LQR (1000, 10, 0.1)", eight);
  EXPECT_EQ(eight.failed_steps, 0);
  EXPECT_LT(eight.rms_position_error, 0.3);
  cs.terminal_input_weight = 0.0;  // a state weight without an input weight
  EXPECT_THROW(sim::make_flight_stack(kAirframe, cs), InvalidArgument);
}

TEST(Flight, BadSetUpIsRejectedWithTheArgumentNamed) {
  sim::FlightControllerSettings cs;
  cs.kind = sim::FlightControllerKind::Pid;
  cs.translational.tilt_max = 1.2;  // beyond the airframe's 45°
  try {
    sim::make_flight_stack(kAirframe, cs);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "settings.translational.tilt_max");
  }
  cs.translational.tilt_max = 0.6;
  sim::FlightStack pid = sim::make_flight_stack(kAirframe, cs);
  sim::FlightSettings fs;
  fs.inner.sample_time = 0.01;  // not the outer model's 0.02 s
  EXPECT_THROW(sim::Flight(kAirframe, pid, mpc::Reference::constant(hover_at(Vector3::Zero())), fs),
               InvalidArgument);
  fs = sim::FlightSettings{};
  fs.duration = 0.001;
  EXPECT_THROW(sim::Flight(kAirframe, pid, mpc::Reference::constant(hover_at(Vector3::Zero())), fs),
               InvalidArgument);
  EXPECT_THROW(sim::flight_controller_kind("lqr"), InvalidArgument);
  EXPECT_EQ(sim::flight_controller_kind("pid"), sim::FlightControllerKind::Pid);
}
