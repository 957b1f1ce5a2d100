// The CSTR example of Pannocchia & Rawlings (AIChE J. 2003): a nonlinear plant, a linear
// controller (exact steady-state target for the controlled outputs c and h, LQR regulator) and
// the offset-free estimator. A 10 % step in the unmeasured inlet flow F0: with the paper's
// disturbance model (n_d = p = 3: output disturbances on c and h, an input disturbance on F) the
// controlled outputs return to their setpoints exactly; with output disturbances on c and h only
// (n_d = 2 < p) an offset remains (the paper's point).
// The loop itself is sim::run_cstr_offset_free (shared with the demo "offset_free").
#include <gtest/gtest.h>

#include "trackmpc/core.hpp"
#include "trackmpc/estimation.hpp"
#include "trackmpc/sim/cstr_offset_free.hpp"

using namespace trackmpc;

TEST(CstrOffsetFree, PaperDisturbanceModelRemovesOffset) {
  const sim::CstrParameters p;
  const sim::CstrLinearisation lin = sim::cstr_linearise(p, sim::cstr_steady_state(p), 1.0);
  // n_d = 3: D_d puts d1 on c and d2 on h; d3 enters like the outlet flow F (B_d = B[:,1]).
  const sim::CstrDisturbanceModels dms = sim::cstr_disturbance_models(lin);
  const estimation::DisturbanceModel& good = dms.paper;
  ASSERT_EQ(good.nd(), 3);
  EXPECT_TRUE(good.Bd.col(2) == lin.model.B().col(1));
  EXPECT_EQ(good.Dd(0, 0), 1.0);
  EXPECT_EQ(good.Dd(2, 1), 1.0);
  EXPECT_NO_THROW(estimation::check_detectable(lin.model, good));
  const sim::CstrOffsetFreeRun with = sim::run_cstr_offset_free(good, 250);
  EXPECT_EQ(with.estimator_failures, 0);
  EXPECT_EQ(with.y.size(), 250u);
  EXPECT_LT(with.offset_c, 1e-6);
  EXPECT_LT(with.offset_h, 1e-6);
  EXPECT_LT(with.max_innovation, 1e-6);

  // n_d = 2 output disturbances on c and h: detectable, but n_d < p, and the level offset stays.
  const estimation::DisturbanceModel& bad = dms.outputs_only;
  ASSERT_EQ(bad.nd(), 2);
  EXPECT_EQ(bad.Bd.norm(), 0.0);
  EXPECT_NO_THROW(estimation::check_detectable(lin.model, bad));
  const sim::CstrOffsetFreeRun without = sim::run_cstr_offset_free(bad, 250);
  EXPECT_EQ(without.estimator_failures, 0);
  // Measured: about 2e-3 kmol/m³ in c and 0.1 m in h.
  EXPECT_GT(without.offset_h, 1e-2) << "h offset " << without.offset_h;
  EXPECT_GT(without.offset_c, 1e-4) << "c offset " << without.offset_c;
}

TEST(CstrOffsetFree, BadInput) {
  EXPECT_THROW(sim::run_cstr_offset_free(estimation::DisturbanceModel{}, 10), InvalidArgument);
  const sim::CstrParameters p;
  const sim::CstrLinearisation lin = sim::cstr_linearise(p, sim::cstr_steady_state(p), 1.0);
  EXPECT_THROW(sim::run_cstr_offset_free(sim::cstr_disturbance_models(lin).paper, 0),
               InvalidArgument);
  // n_d = 4 > p = 3 is not detectable: the estimator's set-up refuses it.
  estimation::DisturbanceModel too_many{Matrix::Zero(3, 4), Matrix::Identity(3, 4)};
  EXPECT_THROW(sim::run_cstr_offset_free(too_many, 10), InvalidArgument);
}
