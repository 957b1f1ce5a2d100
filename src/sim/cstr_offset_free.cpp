#include "trackmpc/sim/cstr_offset_free.hpp"

#include <Eigen/LU>
#include <cmath>

#include "trackmpc/core/error.hpp"
#include "trackmpc/estimation/offset_free_estimator.hpp"
#include "trackmpc/model/riccati.hpp"

namespace trackmpc::sim {

CstrDisturbanceModels cstr_disturbance_models(const CstrLinearisation& lin) {
  CstrDisturbanceModels out;
  out.paper.Bd = Matrix::Zero(3, 3);
  out.paper.Dd = Matrix::Zero(3, 3);
  out.paper.Bd.col(2) = lin.model.B().col(1);
  out.paper.Dd(0, 0) = 1;
  out.paper.Dd(2, 1) = 1;
  out.outputs_only.Bd = Matrix::Zero(3, 2);
  out.outputs_only.Dd = Matrix::Zero(3, 2);
  out.outputs_only.Dd(0, 0) = 1;
  out.outputs_only.Dd(2, 1) = 1;
  return out;
}

CstrOffsetFreeRun run_cstr_offset_free(const estimation::DisturbanceModel& dm, Index steps,
                                       Index disturbance_at, const CstrParameters& p) {
  if (dm.nd() < 1) {
    throw InvalidArgument("dm", "expected a disturbance model with n_d >= 1, got n_d = 0");
  }
  if (steps < 1) {
    throw InvalidArgument("steps", "expected at least one sample, got " + std::to_string(steps));
  }
  const CstrSteadyState ss = cstr_steady_state(p);
  const CstrLinearisation lin = cstr_linearise(p, ss, 1.0);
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
  // Kalman weights in the paper's spirit: small state noise, the last disturbance driven
  // hardest, measurement noise 5e-4 of the steady-state values.
  estimation::KalmanSettings ks;
  ks.Qx = 1e-5 * Matrix::Identity(3, 3);
  ks.Qd = 1e-5 * Matrix::Identity(dm.nd(), dm.nd());
  ks.Qd(dm.nd() - 1, dm.nd() - 1) = 1.0;
  ks.Rv = (5e-4 * ss.x).cwiseAbs2().asDiagonal();
  estimation::OffsetFreeEstimator est(m, dm, ks);

  CstrPlant plant(p);
  plant.add_inlet_flow_disturbance(
      DisturbanceSignal::step(Vector::Constant(1, 0.1 * p.F0), disturbance_at));
  CstrOffsetFreeRun run;
  Vector u = Vector::Zero(2), rhs(5);
  for (Index k = 0; k < steps; ++k) {
    const Vector y = plant.output() - ss.x;  // deviation variables
    if (est.update(u, y) != Status::Ok) ++run.estimator_failures;
    rhs << dm.Bd * est.d_hat(), -H * dm.Dd * est.d_hat();  // setpoint: the steady state
    const Vector target = Glu.solve(rhs);
    u = lq.K * (est.x_hat() - target.head(3)) + target.tail(2);
    run.y.push_back(y);
    run.u.push_back(u);
    run.d_hat.push_back(est.d_hat());
    plant.step(ss.u + u);
  }
  const Vector dx = plant.state() - ss.x;
  run.offset_c = std::abs(dx[0]);
  run.offset_h = std::abs(dx[2]);
  run.max_innovation = est.innovation().cwiseAbs().maxCoeff();
  return run;
}

}  // namespace trackmpc::sim
