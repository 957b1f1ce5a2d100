#include "trackmpc/sim/cstr_offset_free.hpp"

#include <cmath>

#include "trackmpc/core/error.hpp"
#include "trackmpc/estimation/offset_free_estimator.hpp"
#include "trackmpc/model/riccati.hpp"
#include "trackmpc/mpc/target_lqr.hpp"
#include "trackmpc/sim/closed_loop.hpp"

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
  // Controlled outputs H y = (c, h); the exact target (Muske & Rawlings) of the square system
  // [I − A, −B; H C, 0] (x_s, u_s) = (B_d d̂, H (y_sp − C_d d̂)) is the target calculator's
  // exact-first answer for the model (A, B, H C) with the disturbance model (B_d, H D_d), and
  // the LQR law around it is mpc::TargetLqr. The box of Z is the physical range in deviation
  // variables (c, T, h >= 0; Tc, F >= 0; an upper bound of ten times the steady state): inactive
  // along the run, it only gives the target problem its compact Z.
  Matrix H = Matrix::Zero(2, 3);
  H(0, 0) = 1;
  H(1, 2) = 1;
  const model::LinearModel controlled(m.A(), m.B(), H * m.C(), Matrix::Zero(2, 2), 1.0);
  estimation::DisturbanceModel dm_controlled = dm;
  dm_controlled.Dd = H * dm.Dd;
  dm_controlled.d_max = Vector();
  const mpc::Constraints Z = mpc::Constraints::box(-ss.x, 9.0 * ss.x, -ss.u, 9.0 * ss.u);
  mpc::TargetLqrSettings ts;
  ts.Q = Q;
  ts.R = R;
  mpc::TargetLqr controller(controlled, Z, ts, dm_controlled);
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
  ClosedLoopSettings cl;
  cl.steps = steps;
  cl.sample_time = 1.0;
  cl.x_op = ss.x;  // deviation variables around the steady state; y = x is measured
  cl.u_op = ss.u;
  cl.y_op = ss.x;
  ClosedLoop loop(plant, controller, mpc::Reference::constant(Vector::Zero(2)), cl, &est);
  const Trace& tr = loop.run();
  CstrOffsetFreeRun run;
  for (Index k = 0; k < tr.size(); ++k) {
    run.y.emplace_back(tr.y.row(k).transpose());
    run.u.emplace_back(tr.u.row(k).transpose());
    run.d_hat.emplace_back(tr.d_hat.row(k).transpose());
  }
  run.estimator_failures = tr.failed_steps();
  run.offset_c = std::abs(tr.x_end[0]);
  run.offset_h = std::abs(tr.x_end[2]);
  run.max_innovation = est.innovation().cwiseAbs().maxCoeff();
  return run;
}

}  // namespace trackmpc::sim
