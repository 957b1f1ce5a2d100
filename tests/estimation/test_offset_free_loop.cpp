// Closed-loop offset-free tracking (seed eqs. (10)–(11), theory.md D and G.9): the seed's double
// integrator controlled through a mismatched plant with a constant unmeasured input
// disturbance. With the disturbance model B_d = B[:,0] and the offset-free estimator, y → r
// exactly; without it an offset remains, which is measured and asserted not small.
#include <gtest/gtest.h>

#include <cmath>

#include "trackmpc/core.hpp"
#include "trackmpc/estimation.hpp"
#include "trackmpc/model.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/sim/plant.hpp"

using namespace trackmpc;

namespace {

model::LinearModel seed_model() {
  Matrix A(2, 2), B(2, 2), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0, 0.5, 1, 0.5;
  C << 1, 0;
  return model::LinearModel(A, B, C);
}

// The plant: 10 % less input gain than the model, and an unmeasured disturbance of 0.03 on the
// first input from sample 20 on (w enters like u_0 of the plant).
sim::LtiPlant mismatched_plant(const model::LinearModel& m) {
  sim::LtiPlant plant(model::LinearModel(m.A(), 0.9 * m.B(), m.C()));
  plant.add_disturbance(sim::DisturbanceSignal::step(Vector::Constant(1, 0.03), 20),
                        0.9 * m.B().col(0));
  return plant;
}

estimation::DisturbanceModel bounded(estimation::DisturbanceModel dm, double d_max) {
  dm.d_max = Vector::Constant(dm.nd(), d_max);
  return dm;
}

struct LoopResult {
  double final_error;  // |y − r| at the last sample
  double max_u;        // max |u|
  bool all_optimal;
};

// r = 2 for k < 120, then r = −1.5; 300 samples.
double reference(int k) {
  return k < 120 ? 2.0 : -1.5;
}

template <class Control>
LoopResult run_loop(sim::LtiPlant& plant, estimation::OffsetFreeEstimator* est, Control&& control) {
  Vector u = Vector::Zero(2), r(1);
  LoopResult res{0.0, 0.0, true};
  for (int k = 0; k < 300; ++k) {
    const Vector y = plant.output();
    r[0] = reference(k);
    if (est) {
      EXPECT_EQ(est->update(u, y), Status::Ok);
    }
    Status status;
    u = control(plant.state(), r, status);
    res.all_optimal = res.all_optimal && status == Status::Optimal;
    res.max_u = std::max(res.max_u, u.cwiseAbs().maxCoeff());
    res.final_error = std::abs(y[0] - r[0]);
    plant.step(u);
  }
  return res;
}

}  // namespace

TEST(OffsetFreeLoop, MpcForTrackingRemovesOffsetUnderMismatchAndDisturbance) {
  const model::LinearModel m = seed_model();
  const mpc::Constraints Z = mpc::Constraints::symmetric_box(2, 5.0, 2, 0.3);
  const estimation::DisturbanceModel dm = estimation::input_disturbance(m, {0});

  // With the disturbance model: estimator + corrected MPC for tracking (8) with (11).
  sim::LtiPlant plant = mismatched_plant(m);
  estimation::OffsetFreeEstimator est(m, dm);
  mpc::MpcForTracking mft(m, Z, {}, bounded(dm, 0.1));
  const LoopResult with = run_loop(plant, &est, [&](const Vector&, const Vector& r, Status& s) {
    const mpc::MpcForTrackingResult& res = mft.control(est.x_hat(), r, est.d_hat());
    s = res.status;
    return res.u;
  });
  EXPECT_TRUE(with.all_optimal);
  EXPECT_LE(with.max_u, 0.3 + 1e-9);
  EXPECT_LT(with.final_error, 1e-6);
  // d̂ absorbs both the disturbance and the gain mismatch: at the final steady state the
  // corrected model reproduces the measured output exactly.
  EXPECT_LT(est.innovation().norm(), 1e-6);

  // Without it: the nominal controller on the true state leaves an offset.
  sim::LtiPlant plant2 = mismatched_plant(m);
  mpc::MpcForTracking nominal(m, Z);
  const LoopResult without =
      run_loop(plant2, nullptr, [&](const Vector& x, const Vector& r, Status& s) {
        const mpc::MpcForTrackingResult& res = nominal.control(x, r);
        s = res.status;
        return res.u;
      });
  EXPECT_GT(without.final_error, 1e-2) << "measured offset without a disturbance model";
}

TEST(OffsetFreeLoop, TrackingMpcWithPredictorFormEstimator) {
  const model::LinearModel m = seed_model();
  mpc::TrackingMpcSettings s;
  s.horizon = 10;
  const mpc::Constraints Z = mpc::Constraints::symmetric_box(2, 5.0, 2, 0.3);
  const estimation::DisturbanceModel dm = estimation::input_disturbance(m, {0});
  sim::LtiPlant plant = mismatched_plant(m);
  estimation::OffsetFreeEstimator est(m, dm, estimation::KalmanSettings{},
                                      estimation::EstimatorForm::Predictor);
  mpc::TrackingMpc ctrl(m, Z, s, bounded(dm, 0.1));
  const LoopResult with = run_loop(plant, &est, [&](const Vector&, const Vector& r, Status& st) {
    const mpc::TrackingMpcResult& res = ctrl.control(est.x_hat(), r, est.d_hat());
    st = res.status;
    return res.u;
  });
  EXPECT_LE(with.max_u, 0.3 + 1e-9);
  EXPECT_LT(with.final_error, 1e-6);

  sim::LtiPlant plant2 = mismatched_plant(m);
  mpc::TrackingMpc nominal(m, Z, s);
  const LoopResult without =
      run_loop(plant2, nullptr, [&](const Vector& x, const Vector& r, Status& st) {
        const mpc::TrackingMpcResult& res = nominal.control(x, r);
        st = res.status;
        return res.u;
      });
  EXPECT_GT(without.final_error, 1e-2);
}
