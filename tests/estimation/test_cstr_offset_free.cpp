// The CSTR example of Pannocchia & Rawlings (AIChE J. 2003): a nonlinear plant, a linear
// controller (exact steady-state target for the controlled outputs c and h, LQR regulator) and
// the offset-free estimator. A 10 % step in the unmeasured inlet flow F0: with the paper's
// disturbance model (n_d = p = 3: output disturbances on c and h, an input disturbance on F) the
// controlled outputs return to their setpoints exactly; with output disturbances on c and h only
// (n_d = 2 < p) an offset remains (the paper's point).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "trackmpc/core.hpp"
#include "trackmpc/estimation.hpp"
#include "trackmpc/model.hpp"
#include "trackmpc/sim/plant.hpp"

using namespace trackmpc;

namespace {

struct CstrLoop {
  double offset_c, offset_h;  // |c − c_s|, |h − h_s| at the end (deviation variables)
  double max_innovation;      // at the end
};

CstrLoop run_cstr(const estimation::DisturbanceModel& dm, int steps) {
  const sim::CstrParameters p;
  const sim::CstrSteadyState ss = sim::cstr_steady_state(p);
  const sim::CstrLinearisation lin = sim::cstr_linearise(p, ss, 1.0);
  const model::LinearModel& m = lin.model;
  // Weights as in the paper's example: scaled by the steady-state values.
  const Matrix Q = ss.x.cwiseAbs2().cwiseInverse().asDiagonal();
  const Matrix R = ss.u.cwiseAbs2().cwiseInverse().asDiagonal();
  const model::LqrResult lq = model::lqr(m.A(), m.B(), Q, R);
  // Controlled outputs H y = (c, h); exact target (Muske & Rawlings):
  // [I − A, −B; H C, 0] (x_s, u_s) = (B_d d̂, H (y_sp − C_d d̂)), square here (n + 2 = n + m).
  Matrix H = Matrix::Zero(2, 3);
  H(0, 0) = 1;
  H(1, 2) = 1;
  Matrix G(5, 5);
  G << Matrix::Identity(3, 3) - m.A(), -m.B(), H * m.C(), Matrix::Zero(2, 2);
  const Eigen::PartialPivLU<Matrix> Glu(G);
  // Kalman weights in the paper's spirit: small state noise, the F-disturbance driven hardest,
  // measurement noise 5e-4 of the steady-state values.
  estimation::KalmanSettings ks;
  ks.Qx = 1e-5 * Matrix::Identity(3, 3);
  ks.Qd = 1e-5 * Matrix::Identity(dm.nd(), dm.nd());
  ks.Qd(dm.nd() - 1, dm.nd() - 1) = 1.0;
  ks.Rv = (5e-4 * ss.x).cwiseAbs2().asDiagonal();
  estimation::OffsetFreeEstimator est(m, dm, ks);

  sim::CstrPlant plant(p);
  plant.add_inlet_flow_disturbance(
      sim::DisturbanceSignal::step(Vector::Constant(1, 0.1 * p.F0), 10));
  Vector u = Vector::Zero(2), rhs(5);
  for (int k = 0; k < steps; ++k) {
    const Vector y = plant.output() - ss.x;  // deviation variables
    EXPECT_EQ(est.update(u, y), Status::Ok);
    rhs << dm.Bd * est.d_hat(), -H * dm.Dd * est.d_hat();  // setpoint: the steady state
    const Vector target = Glu.solve(rhs);
    u = lq.K * (est.x_hat() - target.head(3)) + target.tail(2);
    plant.step(ss.u + u);
  }
  const Vector dx = plant.state() - ss.x;
  return {std::abs(dx[0]), std::abs(dx[2]), est.innovation().cwiseAbs().maxCoeff()};
}

}  // namespace

TEST(CstrOffsetFree, PaperDisturbanceModelRemovesOffset) {
  const sim::CstrParameters p;
  const sim::CstrLinearisation lin = sim::cstr_linearise(p, sim::cstr_steady_state(p), 1.0);
  // n_d = 3: D_d puts d1 on c and d2 on h; d3 enters like the outlet flow F (B_d = B[:,1]).
  estimation::DisturbanceModel good{Matrix::Zero(3, 3), Matrix::Zero(3, 3)};
  good.Bd.col(2) = lin.model.B().col(1);
  good.Dd(0, 0) = 1;
  good.Dd(2, 1) = 1;
  EXPECT_NO_THROW(estimation::check_detectable(lin.model, good));
  const CstrLoop with = run_cstr(good, 250);
  EXPECT_LT(with.offset_c, 1e-6);
  EXPECT_LT(with.offset_h, 1e-6);
  EXPECT_LT(with.max_innovation, 1e-6);

  // n_d = 2 output disturbances on c and h: detectable, but n_d < p, and the level offset stays.
  estimation::DisturbanceModel bad{Matrix::Zero(3, 2), Matrix::Zero(3, 2)};
  bad.Dd(0, 0) = 1;
  bad.Dd(2, 1) = 1;
  EXPECT_NO_THROW(estimation::check_detectable(lin.model, bad));
  const CstrLoop without = run_cstr(bad, 250);
  // Measured: about 2e-3 kmol/m³ in c and 0.1 m in h.
  EXPECT_GT(without.offset_h, 1e-2) << "h offset " << without.offset_h;
  EXPECT_GT(without.offset_c, 1e-4) << "c offset " << without.offset_c;
}
