// Condensing behind the controllers (settings.condensing, qp::Condensing): Auto keeps the plain
// condensed QP on the seed's short horizon and pre-stabilises long, ill-conditioned ones (and
// says so in result().qp.condensing); the pre-stabilised QP gives the same inputs as the plain one
// where the plain one is accurate, as the Riccati interior point on the OcpQp where it is not,
// with every offset cost and terminal; the real-time path stays allocation-free.
#include <gtest/gtest.h>

#include <string>

#include "mpc/mpc_test_systems.hpp"
#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/mpc.hpp"

using namespace trackmpc;
using namespace trackmpc::mpc;
using test::double_integrator;
using test::seed_constraints;
using test::vec;

namespace {

const Vector kX0 = vec({2.91, -1.83});

MpcForTracking for_tracking(qp::Condensing c, OffsetCost offset, TerminalKind t, Index N,
                            qp::Backend b = qp::Backend::DenseActiveSet) {
  MpcForTrackingSettings s;
  s.horizon = N;
  s.offset = offset;
  s.terminal = t;
  s.condensing = c;
  s.backend = b;
  return MpcForTracking(double_integrator(), seed_constraints(), s);
}

// The seed's loop, r = 4.5 for k <= 30 then −2: the inputs (steps x m) and the failures.
template <class Controller>
Matrix seed_inputs(Controller& ctl, Index steps, int& failures, qp::Condensing& used) {
  const model::LinearModel mdl = double_integrator();
  const Vector r1 = vec({4.5}), r2 = vec({-2.0});
  Matrix u(steps, mdl.m());
  Vector x = kX0;
  failures = 0;
  for (Index k = 0; k < steps; ++k) {
    const auto& res = ctl.control(x, k <= 30 ? r1 : r2);
    failures += res.status == Status::Optimal ? 0 : 1;
    used = res.qp.condensing;
    u.row(k) = res.u.transpose();
    x = mdl.A() * x + mdl.B() * res.u;
  }
  return u;
}

TEST(Condensing, NamesRoundTripAndNoneIsNotASetting) {
  for (qp::Condensing c :
       {qp::Condensing::Auto, qp::Condensing::Plain, qp::Condensing::Prestabilised}) {
    qp::Condensing back = qp::Condensing::None;
    ASSERT_TRUE(qp::from_string(qp::to_string(c), back)) << qp::to_string(c);
    EXPECT_EQ(back, c);
  }
  qp::Condensing out = qp::Condensing::Auto;
  EXPECT_FALSE(qp::from_string("none", out));
  EXPECT_FALSE(qp::from_string("banana", out));
  EXPECT_EQ(out, qp::Condensing::Auto);
}

// The seed's Fig. 2 (N = 3): Auto stays plain (the numbers of the seed are unchanged), and the
// pre-stabilised QP, forced, gives the same inputs with every offset cost and both terminals
// (θ and the epigraph variables are transformed like the inputs).
TEST(Condensing, SeedLoopSameInputsPlainAndPrestabilised) {
  for (OffsetCost offset : {OffsetCost::StateQuadratic, OffsetCost::OutputQuadratic,
                            OffsetCost::StateOneNorm, OffsetCost::StateInfNorm}) {
    for (TerminalKind t : {TerminalKind::InvariantSet, TerminalKind::Equality}) {
      const std::string what = std::string(to_string(offset)) + " " + to_string(t);
      const Index N = t == TerminalKind::Equality ? 10 : 3;  // x0 ∉ X_3 with the equality
      MpcForTracking a = for_tracking(qp::Condensing::Auto, offset, t, N);
      MpcForTracking b = for_tracking(qp::Condensing::Prestabilised, offset, t, N);
      int fa = 0, fb = 0;
      qp::Condensing ua = qp::Condensing::None, ub = qp::Condensing::None;
      const Matrix u_a = seed_inputs(a, 80, fa, ua), u_b = seed_inputs(b, 80, fb, ub);
      EXPECT_EQ(ua, qp::Condensing::Plain) << what;
      EXPECT_EQ(ub, qp::Condensing::Prestabilised) << what;
      EXPECT_EQ(fa, 0) << what;
      EXPECT_EQ(fb, 0) << what;
      EXPECT_LT((u_a - u_b).cwiseAbs().maxCoeff(), 1e-7) << what;
      // The reported size is that of the QP solved: the pre-stabilised QP's bounded inputs are
      // general rows (N·m more, the seed's box on u), with the same variables.
      EXPECT_EQ(b.qp_variables(), a.qp_variables()) << what;
      EXPECT_EQ(b.qp_constraints(), a.qp_constraints() + N * 2) << what;
    }
  }
}

// A jerk-driven triple integrator (position, velocity, acceleration; h = 0.3 s) over N = 100:
// plain condensing predicts with A^k, whose entries grow as k², so the condensed Hessian is ill
// conditioned and Auto pre-stabilises; its inputs agree with the Riccati interior point's on the
// OcpQp itself over a closed loop to a new set-point, and the loop converges.
TEST(Condensing, AutoPrestabilisesLongHorizonsAndAgreesWithTheIpm) {
  const double h = 0.3;
  Matrix A(3, 3), B(3, 1), C(1, 3);
  A << 1, h, h * h / 2, 0, 1, h, 0, 0, 1;
  B << h * h * h / 6, h * h / 2, h;
  C << 1, 0, 0;
  const model::LinearModel mdl(A, B, C);
  const Constraints Z = Constraints::symmetric_box(3, 2.0, 1, 0.4);
  auto make = [&](qp::Condensing c, qp::Backend b) {
    MpcForTrackingSettings s;
    s.horizon = 100;
    s.terminal = TerminalKind::Equality;
    s.R = 0.01 * Matrix::Identity(1, 1);
    s.condensing = c;
    s.backend = b;
    if (b == qp::Backend::RiccatiIpm) {  // the reference: tight tolerances
      s.qp.tol_primal = 1e-12;
      s.qp.tol_dual = 1e-12;
      s.qp.tol_complementarity = 1e-13;
    }
    return MpcForTracking(mdl, Z, s);
  };
  MpcForTracking a = make(qp::Condensing::Auto, qp::Backend::DenseActiveSet);
  MpcForTracking ipm = make(qp::Condensing::Auto, qp::Backend::RiccatiIpm);
  MpcForTracking plain = make(qp::Condensing::Plain, qp::Backend::DenseActiveSet);
  const Vector r = vec({1.5});
  Vector x = vec({-1.0, 0.5, 0.0}), tmp(3);
  double du = 0.0, du_plain = 0.0;
  int failures = 0;
  for (int k = 0; k < 80; ++k) {
    const MpcForTrackingResult& rp = plain.control(x, r);
    const MpcForTrackingResult& ra = a.control(x, r);
    const MpcForTrackingResult& ri = ipm.control(x, r);
    failures += ra.status == Status::Optimal && ri.status == Status::Optimal ? 0 : 1;
    EXPECT_EQ(ra.qp.condensing, qp::Condensing::Prestabilised);
    EXPECT_EQ(ri.qp.condensing, qp::Condensing::None);  // the IPM solves the OcpQp itself
    du = std::max(du, (ra.u_pred - ri.u_pred).cwiseAbs().maxCoeff());
    if (rp.status == Status::Optimal) {
      du_plain = std::max(du_plain, (rp.u_pred - ri.u_pred).cwiseAbs().maxCoeff());
    }
    tmp.noalias() = A * x + B * ra.u;
    x = tmp;
  }
  EXPECT_EQ(failures, 0);
  // Against the IPM at 1e-12/1e-13 tolerances: the accuracy goal, 1e-8.
  EXPECT_LT(du, 1e-8);
  EXPECT_NEAR(x(0), 1.5, 1e-6);  // converged to the set-point
  std::printf(
      "[ condensing ] triple integrator N = 100: max |u_pred - u_pred(IPM)| = %.2e "
      "pre-stabilised, %.2e plain (not asserted)\n",
      du, du_plain);
}

TEST(Condensing, InvalidChoicesNameTheSetting) {
  for (qp::Backend b : {qp::Backend::RiccatiIpm, qp::Backend::OcpSolver}) {
    try {
      for_tracking(qp::Condensing::Prestabilised, OffsetCost::StateQuadratic,
                   TerminalKind::InvariantSet, 3, b);
      FAIL() << "expected InvalidArgument for " << qp::to_string(b);
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("settings.condensing"), std::string::npos) << e.what();
    }
  }
  TrackingMpcSettings ts;
  ts.condensing = qp::Condensing::None;
  EXPECT_THROW(TrackingMpc(double_integrator(), seed_constraints(), ts), InvalidArgument);
  // Explicit MPC needs the plain condensed QP.
  MpcForTracking pre = for_tracking(qp::Condensing::Prestabilised, OffsetCost::OutputQuadratic,
                                    TerminalKind::InvariantSet, 3);
  const Vector lo = Vector::Constant(3, -5.0), hi = Vector::Constant(3, 5.0);
  EXPECT_THROW(pre.parametric_qp(lo, hi), InvalidArgument);
}

TEST(Condensing, TrackingMpcSameInputsAndNoAllocation) {
  TrackingMpcSettings plain_s, pre_s;
  plain_s.condensing = qp::Condensing::Plain;
  pre_s.condensing = qp::Condensing::Prestabilised;
  TrackingMpc plain(double_integrator(), seed_constraints(), plain_s);
  TrackingMpc pre(double_integrator(), seed_constraints(), pre_s);
  MpcForTracking mft = for_tracking(qp::Condensing::Prestabilised, OffsetCost::StateOneNorm,
                                    TerminalKind::InvariantSet, 3);
  const model::LinearModel mdl = double_integrator();
  const Vector r = vec({-2.0}), r2 = vec({4.5});
  Vector x = kX0, x2 = kX0, tmp(2);
  double du = 0.0;
  int optimal = 0;
  trackmpc::test::AllocationCounter counter;
  for (int k = 0; k < 200; ++k) {
    const TrackingMpcResult& a = plain.control(x, r);
    const TrackingMpcResult& b = pre.control(x, r);
    optimal += a.status == Status::Optimal && b.status == Status::Optimal ? 1 : 0;
    du = std::max(du, (a.u - b.u).cwiseAbs().maxCoeff());
    tmp.noalias() = mdl.A() * x;
    tmp.noalias() += mdl.B() * b.u;
    x = tmp;
    const MpcForTrackingResult& m = mft.control(x2, (k / 40) % 2 ? r : r2);
    optimal += m.status == Status::Optimal ? 1 : 0;
    tmp.noalias() = mdl.A() * x2;
    tmp.noalias() += mdl.B() * m.u;
    x2 = tmp;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_LT(du, 1e-7);
  EXPECT_EQ(optimal, 400);
}

}  // namespace
