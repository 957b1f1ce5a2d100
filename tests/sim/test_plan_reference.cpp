// Planned motions as MPC references (include/trackmpc/sim/flight_reference.hpp): a jerk-limited
// motion between arbitrary states and a motion primitive, sampled as the state reference
// (p, v, a) and previewed over the horizon, tracked in closed loop by the MPC for tracking on the
// multicopter's outer model (p, v, a; jerk input; T_s = 0.02 s).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "trackmpc/core/error.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/multicopter/jerk_limited_state.hpp"
#include "trackmpc/multicopter/motion_primitive.hpp"
#include "trackmpc/multicopter/outer_loop.hpp"
#include "trackmpc/sim.hpp"
#include "trackmpc/sim/flight_reference.hpp"

using namespace trackmpc;
using multicopter::KinematicState;
using multicopter::StateLimits;

namespace {

constexpr Index kHorizon = 20;

struct LoopResult {
  double max_position_error = 0.0;  ///< max_k ‖p(k) − p_ref(k)‖_∞
  double final_position_error = 0.0;
  int not_optimal = 0;
  int outside_z = 0;  ///< samples whose (x, u) leaves the MPC's constraint set
};

// MPC for tracking with the previewed window r(k..k+N) weighted in the stage cost, closed
// through sim::ClosedLoop on the outer model from x0 (the plan's start).
// Γ depends only on the design and the weights: computed by the first call, reused by the next.
LoopResult track(const multicopter::TranslationalDesign& design, const mpc::Reference& ref,
                 const Vector& x0, Index steps,
                 std::shared_ptr<const mpc::InvariantSetForTracking>& gamma) {
  const model::LinearModel& model = design.model;
  // The flight stack's MPC for tracking (sim/flight.cpp, docs/flight.md): its weights, the
  // output offset cost on the position and Γ as the terminal set (feasible whatever the plan).
  mpc::MpcForTrackingSettings ms;
  ms.horizon = kHorizon;
  Vector q(9), w(model.p()), qs(model.p());
  q << Vector3::Constant(10.0), Vector3::Constant(1.0), Vector3::Constant(0.1);
  ms.Q = q.asDiagonal();
  ms.R = 0.01 * Matrix::Identity(3, 3);
  ms.max_set_iterations = 1000;
  ms.offset = mpc::OffsetCost::OutputQuadratic;
  qs.setConstant(1e-2);
  qs.head<3>().setConstant(1000.0);
  ms.Q_s = qs.asDiagonal();
  ms.preview = kHorizon;
  w.setConstant(1.0);  // acceleration (and jerk)
  w.head<3>().setConstant(1000.0);
  w.segment<3>(3).setConstant(100.0);
  ms.Q_preview = w.asDiagonal();
  ms.invariant_set = gamma;
  mpc::MpcForTracking mpc(model, design.constraints, ms);
  gamma = mpc.shared_invariant_set();
  sim::LtiPlant plant(design.model, x0);
  sim::ClosedLoopSettings ls;
  ls.steps = steps;
  ls.sample_time = design.model.sample_time();
  sim::ClosedLoop loop(plant, mpc, ref, ls);
  const sim::Trace& tr = loop.run();
  LoopResult out;
  for (Index k = 0; k < steps; ++k) {
    const Vector x = tr.x.row(k).transpose(), u = tr.u.row(k).transpose();
    const Vector r = tr.r.row(k).transpose();
    const double e = (x.head<3>() - r.head<3>()).cwiseAbs().maxCoeff();
    out.max_position_error = std::max(out.max_position_error, e);
    out.not_optimal += tr.status[static_cast<std::size_t>(k)] != Status::Optimal;
    out.outside_z += !design.constraints.contains(x, u, 1e-7);
  }
  Vector r_end(model.p());
  ref.value(static_cast<double>(steps) * ls.sample_time, r_end);
  out.final_position_error = (tr.x_end.head<3>() - r_end.head<3>()).cwiseAbs().maxCoeff();
  return out;
}

// Per-axis limits at half of the outer loop's ranges (velocity, jerk, horizontal acceleration).
StateLimits half_of(const multicopter::TranslationalDesign& d) {
  const double v = 0.5 * d.constraints.x_max(3), a = 0.5 * d.acceleration_max_xy;
  return StateLimits{v, -v, a, 0.5 * d.jerk_max};
}

Vector state_of(const std::array<KinematicState, 3>& s) {
  Vector x(9);
  for (Index k = 0; k < 3; ++k) {
    const auto& a = s[static_cast<std::size_t>(k)];
    x(k) = a.p;
    x(3 + k) = a.v;
    x(6 + k) = a.a;
  }
  return x;
}

}  // namespace

TEST(PlanReference, SampledStateTrajectoryHoldsTheTarget) {
  const std::array<KinematicState, 3> s0{KinematicState{0, 0.4, 0}, KinematicState{1, 0, 0.5},
                                         KinematicState{0, 0, 0}};
  const std::array<KinematicState, 3> sf{KinematicState{1.5, 0, 0}, KinematicState{0, 0.2, 0},
                                         KinematicState{-0.5, 0, 0}};
  multicopter::StateTrajectory move;
  ASSERT_EQ(move.plan(s0, sf, StateLimits{1.0, -1.0, 2.0, 4.0}), Status::Ok);
  const double dt = 0.02;
  const mpc::Reference r = sim::flat_reference(move, dt);
  ASSERT_EQ(r.size(), 9);
  Vector b(9);
  Vector3 p, v, acc, j;
  for (double t : {0.0, 0.36, 0.5 * move.duration(), move.duration()}) {
    const double ts = std::round(t / dt) * dt;
    ASSERT_EQ(r.value(ts, b), Status::Ok);
    move.evaluate(ts, p, v, acc, j);
    EXPECT_LT((b.head<3>() - p).norm(), 1e-12) << ts;
    EXPECT_LT((b.segment<3>(3) - v).norm(), 1e-12) << ts;
    EXPECT_LT((b.segment<3>(6) - acc).norm(), 1e-12) << ts;
  }
  // After the end: the target state, with its velocity.
  ASSERT_EQ(r.value(move.duration() + 1.0, b), Status::Ok);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(b(k), sf[static_cast<std::size_t>(k)].p, 1e-9);
    EXPECT_NEAR(b(3 + k), sf[static_cast<std::size_t>(k)].v, 1e-9);
  }
  EXPECT_THROW(sim::flat_reference(multicopter::StateTrajectory{}, dt), InvalidArgument);
  EXPECT_THROW(sim::flat_reference(move, 0.0), InvalidArgument);
  EXPECT_THROW(sim::flat_reference(multicopter::MotionPrimitive{}, dt), InvalidArgument);
}

TEST(PlanReference, MpcForTrackingFollowsAJerkLimitedMoveAndAMotionPrimitive) {
  const multicopter::TranslationalDesign design =
      multicopter::translational_design(multicopter::Vehicle{});
  // Moving and accelerating at the start, arriving at rest 2.5 m away in x, 1 m in y, 0.5 m up.
  const std::array<KinematicState, 3> s0{KinematicState{0, 0.5, 0.0}, KinematicState{0, -0.3, 0.4},
                                         KinematicState{0, 0, 0}};
  const std::array<KinematicState, 3> sf{KinematicState{2.5, 0, 0}, KinematicState{1.0, 0, 0},
                                         KinematicState{0.5, 0, 0}};
  multicopter::StateTrajectory move;
  ASSERT_EQ(move.plan(s0, sf, half_of(design)), Status::Ok);
  const double dt = design.model.sample_time();
  const Index steps = static_cast<Index>(std::ceil(move.duration() / dt)) + 100;
  std::shared_ptr<const mpc::InvariantSetForTracking> gamma;
  const LoopResult r = track(design, sim::flat_reference(move, dt), state_of(s0), steps, gamma);
  EXPECT_EQ(r.not_optimal, 0);
  EXPECT_EQ(r.outside_z, 0);
  EXPECT_LT(r.max_position_error, 0.05);  // m, along a move of 2.7 m
  EXPECT_LT(r.final_position_error, 1e-3);

  // A motion primitive (minimum jerk over 3 s) from a moving start to rest.
  multicopter::MotionPrimitive prim;
  const Vector3 p0(0, 0, 0), v0(0.5, 0, 0), a0(0, 0, 0);
  ASSERT_EQ(
      prim.generate(
          p0, v0, a0,
          multicopter::EndState::full(Vector3(2, 1, 0.5), Vector3::Zero(), Vector3::Zero()), 3.0),
      Status::Ok);
  Vector x0 = Vector::Zero(9);
  x0.segment<3>(3) = v0;
  const Index prim_steps = 200;  // 4 s: the 3 s primitive and 1 s at its end
  const LoopResult q = track(design, sim::flat_reference(prim, dt), x0, prim_steps, gamma);
  EXPECT_EQ(q.not_optimal, 0);
  EXPECT_EQ(q.outside_z, 0);
  EXPECT_LT(q.max_position_error, 0.02);  // m, along a move of 2.3 m
  EXPECT_LT(q.final_position_error, 1e-3);
}
