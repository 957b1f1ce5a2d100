// sim/ plants: the LTI plant's disturbance signals and noise, and the CSTR of Pannocchia &
// Rawlings (2003): steady state, Jacobian against finite differences, RK4 against the
// linearisation.
#include <gtest/gtest.h>

#include <cmath>

#include "trackmpc/core.hpp"
#include "trackmpc/model.hpp"
#include "trackmpc/sim/plant.hpp"

using namespace trackmpc;
using namespace trackmpc::sim;

TEST(DisturbanceSignal, ConstantStepRamp) {
  const Vector v = Vector::Constant(1, 2.0);
  EXPECT_EQ(DisturbanceSignal::constant(v).at(0)[0], 2.0);
  const DisturbanceSignal s = DisturbanceSignal::step(v, 5);
  EXPECT_EQ(s.at(4)[0], 0.0);
  EXPECT_EQ(s.at(5)[0], 2.0);
  EXPECT_EQ(s.at(50)[0], 2.0);
  const DisturbanceSignal r = DisturbanceSignal::ramp(Vector::Constant(1, 0.1), 10);
  EXPECT_EQ(r.at(10)[0], 0.0);
  EXPECT_NEAR(r.at(15)[0], 0.5, 1e-15);
}

TEST(LtiPlant, DynamicsDisturbancesAndNoise) {
  Matrix A(2, 2), B(2, 1), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0.5, 1;
  C << 1, 0;
  LtiPlant plant(model::LinearModel(A, B, C), (Vector(2) << 1, 0).finished());
  plant.add_disturbance(DisturbanceSignal::step(Vector::Constant(1, 0.2), 1), B,
                        Matrix::Constant(1, 1, 0.5));
  EXPECT_EQ(plant.output()[0], 1.0);
  plant.step(Vector::Constant(1, 1.0));  // k = 0: no disturbance yet
  EXPECT_NEAR(plant.state()[0], 1.5, 1e-15);
  EXPECT_NEAR(plant.state()[1], 1.0, 1e-15);
  EXPECT_NEAR(plant.output()[0], 1.5 + 0.1, 1e-15);  // Dw w(1)
  plant.step(Vector::Zero(1));                       // k = 1: w = 0.2 enters through B
  EXPECT_NEAR(plant.state()[0], 1.5 + 1.0 + 0.1, 1e-15);
  EXPECT_NEAR(plant.state()[1], 1.0 + 0.2, 1e-15);
  EXPECT_EQ(plant.sample(), 2);
  // Noise: reproducible from its seed, fixed within a sample.
  LtiPlant a(model::LinearModel(A, B, C)), b(model::LinearModel(A, B, C));
  a.set_measurement_noise(Vector::Constant(1, 0.1), 42);
  b.set_measurement_noise(Vector::Constant(1, 0.1), 42);
  double sum2 = 0.0;
  for (int k = 0; k < 2000; ++k) {
    EXPECT_EQ(a.output()[0], a.output()[0]);
    EXPECT_EQ(a.output()[0], b.output()[0]);
    sum2 += a.output()[0] * a.output()[0];
    a.step(Vector::Zero(1));
    b.step(Vector::Zero(1));
  }
  EXPECT_NEAR(std::sqrt(sum2 / 2000), 0.1, 0.01);
  EXPECT_THROW(
      plant.add_disturbance(DisturbanceSignal::constant(Vector::Ones(1)), Matrix::Ones(3, 1)),
      DimensionError);
  EXPECT_THROW(plant.step(Vector::Zero(2)), DimensionError);
  EXPECT_THROW(LtiPlant(model::LinearModel(A, B, C), Vector::Zero(3)), DimensionError);
}

TEST(Cstr, SteadyStateOfThePaper) {
  const CstrParameters p;
  const CstrSteadyState s = cstr_steady_state(p);
  // Pannocchia & Rawlings (2003) / Rawlings–Mayne–Diehl Example 1.11 operating point.
  EXPECT_NEAR(s.x[0], 0.8778, 1e-4);
  EXPECT_NEAR(s.x[1], 324.50, 1e-2);
  EXPECT_NEAR(s.x[2], 0.659, 1e-12);
  EXPECT_LT(cstr_rhs(p, s.x, s.u, s.F0).norm(), 1e-9);
}

// The steady state is the one of the given inlet flow p.F0 (it used to be F0 = 0.1 whatever p
// said, so a plant with another F0 started away from its "steady state").
TEST(Cstr, SteadyStateFollowsTheInletFlowOfTheParameters) {
  CstrParameters p;
  p.F0 = 0.12;
  const CstrSteadyState s = cstr_steady_state(p);
  EXPECT_EQ(s.F0, 0.12);
  EXPECT_EQ(s.u[1], 0.12);  // outlet = inlet
  EXPECT_LT(cstr_rhs(p, s.x, s.u, p.F0).norm(), 1e-9);
  EXPECT_GT(std::abs(s.x[1] - cstr_steady_state(CstrParameters{}).x[1]), 0.1);  // another point
  CstrPlant plant(p);  // starts at that steady state and stays there under u_s
  plant.reset(s.x);
  for (int k = 0; k < 20; ++k) plant.step(s.u);
  EXPECT_LT((plant.state() - s.x).cwiseAbs().maxCoeff(), 1e-8);
  p.F0 = 0.0;
  EXPECT_THROW(cstr_steady_state(p), InvalidArgument);
}

TEST(Cstr, JacobianAgainstFiniteDifferences) {
  const CstrParameters p;
  const CstrSteadyState s = cstr_steady_state(p);
  const CstrLinearisation lin = cstr_linearise(p, s, 1.0);
  // Central differences in each of (c, T, h, Tc, F, F0).
  Vector z(6);
  z << s.x, s.u, s.F0;
  for (int j = 0; j < 6; ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(z[j]));
    Vector zp = z, zm = z;
    zp[j] += h;
    zm[j] -= h;
    const Vector fd = (cstr_rhs(p, zp.head(3), zp.segment(3, 2), zp[5]) -
                       cstr_rhs(p, zm.head(3), zm.segment(3, 2), zm[5])) /
                      (2 * h);
    Vector an(3);
    if (j < 3)
      an = lin.Ac.col(j);
    else if (j < 5)
      an = lin.Bc.col(j - 3);
    else
      an = lin.Bpc.col(0);
    EXPECT_LT((fd - an).norm(), 1e-6 * std::max(1.0, an.norm())) << "column " << j;
  }
  EXPECT_EQ(lin.model.n(), 3);
  EXPECT_EQ(lin.model.m(), 2);
  EXPECT_EQ(lin.model.p(), 3);
}

TEST(Cstr, Rk4AgreesWithTheLinearisationForSmallSteps) {
  const CstrParameters p;
  const CstrSteadyState s = cstr_steady_state(p);
  const CstrLinearisation lin = cstr_linearise(p, s, 1.0);
  CstrPlant plant(p);
  EXPECT_LT((plant.state() - s.x).norm(), 1e-12);
  plant.step(s.u);
  EXPECT_LT((plant.state() - s.x).norm(), 1e-9);  // the steady state stays put
  // A small input step: nonlinear vs linear one-step responses agree to second order.
  for (double eps : {1e-2, 1e-3}) {
    CstrPlant q(p);
    const Vector du = (Vector(2) << 1.0, -0.001).finished() * eps;
    q.step(s.u + du);
    const Vector dx_lin = lin.model.B() * du;
    const Vector dx = q.state() - s.x;
    EXPECT_LT((dx - dx_lin).norm(), 50 * eps * eps + 1e-9) << eps;
  }
  // The inlet-flow disturbance raises the level (dh/dt = (F0 − F)/(π r²)).
  CstrPlant d(p);
  d.add_inlet_flow_disturbance(DisturbanceSignal::constant(Vector::Constant(1, 0.01)));
  EXPECT_NEAR(d.inlet_flow(0), 0.11, 1e-15);
  d.step(s.u);
  EXPECT_GT(d.state()[2], s.x[2]);
  EXPECT_THROW(d.step(Vector::Zero(3)), DimensionError);
}
