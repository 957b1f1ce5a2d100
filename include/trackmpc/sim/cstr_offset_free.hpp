#pragma once
// The offset-free CSTR closed loop of Pannocchia & Rawlings (AIChE J. 49(2), 2003, example 1;
// theory.md D): the nonlinear reactor (CstrPlant), a linear controller around the steady state
// (mpc::TargetLqr: the exact steady-state target for the controlled outputs c and h, the LQR
// regulator) and the
// offset-free Kalman estimator, with a step in the unmeasured inlet flow F0. Shared by the demo
// "offset_free" and tests/estimation/test_cstr_offset_free.cpp. Simulation code (allocates).
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/sim/plant.hpp"

namespace trackmpc::sim {

/// The paper's two disturbance models for the linearised CSTR (y = (c, T, h), u = (Tc, F)).
struct CstrDisturbanceModels {
  /// n_d = p = 3: d1 on c and d2 on h (D_d), d3 entering like the outlet flow F (B_d = B[:,1]):
  /// offset-free.
  estimation::DisturbanceModel paper;
  /// n_d = 2 < p: output disturbances on c and h only; detectable, but h (and c) keep an offset.
  estimation::DisturbanceModel outputs_only;
};
CstrDisturbanceModels cstr_disturbance_models(const CstrLinearisation& lin);

/// One closed loop, in deviation variables from cstr_steady_state(p).
struct CstrOffsetFreeRun {
  std::vector<Vector> y, u, d_hat;    ///< per sample: measured output, applied input, estimate
  Index estimator_failures = 0;       ///< samples whose estimator update (or target) failed
  double offset_c = 0, offset_h = 0;  ///< |c − c_s|, |h − h_s| after the last step
  double max_innovation = 0;          ///< max |innovation| of the last update
};

/// Runs `steps` samples (1 min each) of the loop with disturbance model `dm` (n_d >= 1); the
/// inlet flow steps up by 10 % of F0 at sample `disturbance_at`. Weights as in the paper's
/// example: Q = diag(1/x_s²), R = diag(1/u_s²); Kalman Qx = 1e-5 I, Qd = 1e-5 I with the last
/// disturbance driven hardest (1), Rv = (5e-4 x_s)². Throws InvalidArgument for n_d = 0 or
/// steps < 1, and like OffsetFreeEstimator for a model that is not detectable.
CstrOffsetFreeRun run_cstr_offset_free(const estimation::DisturbanceModel& dm, Index steps,
                                       Index disturbance_at = 10, const CstrParameters& p = {});

}  // namespace trackmpc::sim
