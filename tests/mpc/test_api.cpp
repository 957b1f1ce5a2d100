// The real-time contract (zero heap allocations per control() call) and bad inputs (clear
// errors at set-up, statuses and safe fallbacks at run time).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/progress.hpp"
#include "trackmpc/mpc.hpp"

using namespace trackmpc;
using namespace trackmpc::mpc;

namespace {
model::LinearModel di() {
  Matrix A(2, 2), B(2, 2), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0, 0.5, 1, 0.5;
  C << 1, 0;
  return model::LinearModel(A, B, C);
}
Constraints Z() {
  return Constraints::symmetric_box(2, 5.0, 2, 0.3);
}
Vector v2(double a, double b) {
  return (Vector(2) << a, b).finished();
}
Vector v1(double a) {
  return (Vector(1) << a).finished();
}

template <class F>
void expect_throw_naming(F f, const std::string& name) {
  try {
    f();
    ADD_FAILURE() << "expected an exception naming " << name;
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
}
}  // namespace

namespace {
// Runs `calls` closed-loop steps of `step(x) -> u` inside an AllocationCounter.
template <class Step>
std::size_t allocations(Vector x, int calls, Step step) {
  const model::LinearModel m = di();
  const Matrix A = m.A(), B = m.B();
  Vector tmp(x.size());
  test::AllocationCounter counter;
  for (int k = 0; k < calls; ++k) {
    const Vector& u = step(k, x);
    tmp.noalias() = A * x;
    tmp.noalias() += B * u;
    x = tmp;
  }
  return counter.count();
}
}  // namespace

TEST(RealTime, ZeroAllocationsOver1000Calls) {
  const Vector x0 = v2(2.91, -1.83);
  const Vector r1 = v1(-2.0), r2 = v1(4.5), d = v1(0.02);
  auto ref = [&](int k) -> const Vector& { return (k / 40) % 2 == 0 ? r2 : r1; };
  {
    MpcForTracking mft(di(), Z());
    EXPECT_EQ(allocations(x0, 1000,
                          [&](int k, const Vector& x) -> const Vector& {
                            return mft.control(x, ref(k)).u;
                          }),
              0u);
    EXPECT_EQ(mft.result().status, Status::Optimal);
  }
  {
    MpcForTrackingSettings s;
    s.offset = OffsetCost::StateOneNorm;
    s.terminal = TerminalKind::Equality;
    s.horizon = 10;
    MpcForTracking mft(di(), Z(), s);
    EXPECT_EQ(allocations(x0, 1000,
                          [&](int k, const Vector& x) -> const Vector& {
                            return mft.control(x, ref(k)).u;
                          }),
              0u);
    EXPECT_EQ(mft.result().status, Status::Optimal);
  }
  estimation::DisturbanceModel dist;
  dist.Bd = di().B().col(0);
  dist.Dd = Matrix::Zero(1, 1);
  dist.d_max = v1(0.05);
  {
    MpcForTracking mft(di(), Z(), {}, dist);
    EXPECT_EQ(allocations(v2(1, 0), 1000,
                          [&](int k, const Vector& x) -> const Vector& {
                            return mft.control(x, ref(k), d).u;
                          }),
              0u);
    EXPECT_EQ(mft.result().status, Status::Optimal);
  }
  {
    TrackingMpc mpc(di(), Z());
    EXPECT_EQ(
        allocations(x0, 1000,
                    [&](int, const Vector& x) -> const Vector& { return mpc.control(x, r1).u; }),
        0u);
    EXPECT_EQ(mpc.result().status, Status::Optimal);
    // Infeasible steps (fallbacks) are allocation-free too.
    EXPECT_EQ(
        allocations(x0, 1000,
                    [&](int, const Vector& x) -> const Vector& { return mpc.control(x, r2).u; }),
        0u);
  }
  {
    TrackingMpc mpc(di(), Z(), {}, dist);
    EXPECT_EQ(
        allocations(v2(1, 0), 1000,
                    [&](int, const Vector& x) -> const Vector& { return mpc.control(x, r1, d).u; }),
        0u);
  }
  {
    SteadyStateTarget target(di(), Z());
    const Vector bad = Vector::Zero(3);
    const Vector seven = v1(7.0);
    test::AllocationCounter counter;
    for (int k = 0; k < 1000; ++k) {
      target.solve(ref(k));
      target.solve(seven);
      target.solve(bad);
    }
    EXPECT_EQ(counter.count(), 0u);
  }
}

TEST(BadInputs, SetUpErrors) {
  TrackingMpcSettings s;
  s.horizon = 0;
  expect_throw_naming([&] { TrackingMpc(di(), Z(), s); }, "settings.horizon");
  MpcForTrackingSettings m;
  m.horizon = 0;
  expect_throw_naming([&] { MpcForTracking(di(), Z(), m); }, "settings.horizon");
  TrackingMpcSettings q;
  q.Q = -Matrix::Identity(2, 2);
  expect_throw_naming([&] { TrackingMpc(di(), Z(), q); }, "settings.Q");
  MpcForTrackingSettings rr;
  rr.R = Matrix::Zero(2, 2);
  expect_throw_naming([&] { MpcForTracking(di(), Z(), rr); }, "settings.R");
  MpcForTrackingSettings tt;
  tt.T = Matrix::Identity(3, 3);
  expect_throw_naming([&] { MpcForTracking(di(), Z(), tt); }, "settings.T");
  TargetSettings ts;
  ts.Q_s = Matrix::Zero(1, 1);
  expect_throw_naming([&] { SteadyStateTarget(di(), Z(), ts); }, "settings.Q_s");
  ts = TargetSettings();
  ts.lambda = 1.5;
  expect_throw_naming([&] { SteadyStateTarget(di(), Z(), ts); }, "settings.lambda");
  // Empty constraint set.
  Constraints empty = Z();
  empty.u_min(1) = 1.0;
  try {
    TrackingMpc(di(), empty);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
  // (0,0) outside Z without a centre.
  Constraints shifted = Constraints::box(v2(1, 1), v2(2, 2), v2(-1, -1), v2(1, 1));
  expect_throw_naming([&] { SteadyStateTarget(di(), shifted); }, "constraints");
  shifted.center = (Vector(4) << 1.5, 1.5, 0, 0).finished();
  EXPECT_NO_THROW(SteadyStateTarget(di(), shifted));
  // Wrong sizes and NaN.
  Constraints wrong = Z();
  wrong.x_min = Vector::Constant(3, -1);
  EXPECT_THROW(TrackingMpc(di(), wrong), DimensionError);
  Constraints nan = Z();
  nan.u_max(0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(MpcForTracking(di(), nan), InvalidArgument);
  // Disturbance without a steady state: B_d outside the range of [A−I, B].
  Matrix A = Matrix::Identity(2, 2), B = (Matrix(2, 1) << 1, 0).finished();
  Matrix C = (Matrix(1, 2) << 1, 0).finished();
  estimation::DisturbanceModel bad;
  bad.Bd = (Matrix(2, 1) << 0, 1).finished();
  bad.Dd = Matrix::Zero(1, 1);
  bad.d_max = v1(1.0);
  expect_throw_naming(
      [&] {
        SteadyStateTarget(model::LinearModel(A, B, C), Constraints::symmetric_box(2, 1, 1, 1), {},
                          bad);
      },
      "disturbance.Bd");
  // Set-up analysis functions validate too.
  TrackingMpc mpc(di(), Z());
  EXPECT_THROW(mpc.feasible_set(v2(1, 2)), DimensionError);
  EXPECT_THROW(mpc.feasible_set(v1(0.0), 0, 0), InvalidArgument);
  EXPECT_THROW(mpc.is_feasible(v1(0.0), v1(0.0)), DimensionError);
  TrackingMpcSettings eq;
  eq.terminal = TerminalKind::Equality;
  EXPECT_THROW(TrackingMpc(di(), Z(), eq).terminal_set(v1(0.0)), InvalidArgument);
  EXPECT_THROW(Reference::piecewise({0.0, 0.0}, {v1(0.0), v1(1.0)}), InvalidArgument);
  EXPECT_THROW(Reference::piecewise({0.0}, {v1(0.0), v1(1.0)}), InvalidArgument);
  EXPECT_THROW(Reference::piecewise({0.0, 1.0}, {v1(0.0), v2(1.0, 2.0)}), DimensionError);
  EXPECT_THROW(Reference::sine(v1(0.0), v1(1.0), 0.0), InvalidArgument);
  EXPECT_THROW(Reference::sampled(Matrix(1, 0), 0.1), InvalidArgument);
  EXPECT_THROW(Reference::sampled(Matrix::Zero(1, 3), -1.0), InvalidArgument);
  EXPECT_THROW(RedesignedTrackingMpc(di(), Z(), {}, {3}), InvalidArgument);
  EXPECT_THROW(RedesignedTrackingMpc(di(), Z(), {v1(0.0), v1(1.0)}, {3, 4, 5}), InvalidArgument);
  // The controllers' target takes the controller's λ; a conflicting one is an error, not
  // silently overridden.
  TrackingMpcSettings lam;
  lam.target.lambda = 0.5;
  EXPECT_THROW(TrackingMpc(di(), Z(), lam), InvalidArgument);
  MpcForTrackingSettings custom;
  custom.target.use_custom_set = true;
  EXPECT_THROW(MpcForTracking(di(), Z(), custom), InvalidArgument);
  MpcForTrackingSettings none;
  none.terminal = TerminalKind::None;
  EXPECT_THROW(MpcForTracking(di(), Z(), none), InvalidArgument);
}

TEST(BadInputs, RunTimeStatuses) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  MpcForTracking mft(di(), Z());
  TrackingMpc mpc(di(), Z());
  SteadyStateTarget target(di(), Z());
  // Reference of the wrong size.
  EXPECT_EQ(target.solve(v2(1, 2)).status, Status::InvalidInput);
  EXPECT_EQ(target.solve(v1(nan)).status, Status::InvalidInput);
  const MpcForTrackingResult& a = mft.control(v2(0, 0), v2(1, 2));
  EXPECT_EQ(a.status, Status::InvalidInput);
  EXPECT_TRUE(a.u.allFinite());
  EXPECT_LE(a.u.cwiseAbs().maxCoeff(), 0.3);
  // NaN state before any plan exists: the steady input (clipped), never NaN.
  const MpcForTrackingResult& b = mft.control(v2(nan, 0), v1(1.0));
  EXPECT_EQ(b.status, Status::InvalidInput);
  EXPECT_EQ(b.fallback, Fallback::SteadyInput);
  EXPECT_TRUE(b.u.allFinite());
  const TrackingMpcResult& c = mpc.control(v2(nan, 0), v1(1.0));
  EXPECT_EQ(c.status, Status::InvalidInput);
  EXPECT_TRUE(c.u.allFinite());
  // Wrong state size.
  EXPECT_EQ(mpc.control(Vector::Zero(3), v1(1.0)).status, Status::InvalidInput);
  // After a successful solve a NaN state uses the stored plan.
  ASSERT_EQ(mft.control(v2(1, 0), v1(1.0)).status, Status::Optimal);
  const Vector next = mft.result().u_pred.col(1);
  const MpcForTrackingResult& d = mft.control(v2(nan, nan), v1(1.0));
  EXPECT_EQ(d.fallback, Fallback::ShiftedPlan);
  EXPECT_LT((d.u - next).norm(), 1e-12);
  // A state outside X: reported infeasible with a saturated terminal-law input.
  mft.reset();
  const MpcForTrackingResult& e = mft.control(v2(7, 0), v1(1.0));
  EXPECT_EQ(e.status, Status::PrimalInfeasible);
  EXPECT_EQ(e.fallback, Fallback::TerminalLaw);
  EXPECT_LE(e.u.cwiseAbs().maxCoeff(), 0.3 + 1e-15);
  // Wrong disturbance size.
  EXPECT_EQ(mft.control(v2(0, 0), v1(1.0), v1(0.1)).status, Status::InvalidInput);
}

TEST(Parametrisation, BasisFactsAndReachability) {
  // Two outputs but only one "free" steady-state direction in y: y = (x1, x1 + x2) on the double
  // integrator pins nothing; an output y2 = x2 − u1 (always 0 at steady state) is pinned.
  Matrix A(2, 2), B(2, 2), C(2, 2), D(2, 2);
  A << 1, 1, 0, 1;
  B << 0, 0.5, 1, 0.5;
  C << 1, 0, 0, 1;
  D << 0, 0, -1, 0;
  const SteadyStateParametrisation par(model::LinearModel(A, B, C, D));
  EXPECT_EQ(par.n_theta(), 2);
  EXPECT_FALSE(par.every_output_reachable());
  ASSERT_EQ(par.constrained_outputs().size(), 1u);
  EXPECT_EQ(par.constrained_outputs()[0], 1);
  EXPECT_NE(par.reachability_message().find("y[1]"), std::string::npos);
  TargetSettings ts;
  ts.require_every_output_reachable = true;
  expect_throw_naming([&] { SteadyStateTarget(model::LinearModel(A, B, C, D), Z(), ts); }, "model");
  // An unreachable y2 ≠ 0 gives the closest admissible steady state, flagged.
  SteadyStateTarget t(model::LinearModel(A, B, C, D), Z());
  const TargetResult& res = t.solve(v2(1.0, 0.5));
  EXPECT_EQ(res.status, Status::Optimal);
  EXPECT_FALSE(res.admissible);
  EXPECT_NEAR(res.y_s(1), 0.0, 1e-9);
  const TargetResult& ok = t.solve(v2(1.0, 0.0));
  EXPECT_TRUE(ok.admissible);
  EXPECT_NEAR(ok.y_s(0), 1.0, 1e-7);
}

TEST(Disturbance, CorrectedTargetAndOffsetFreeSteadyState) {
  // x+ = Ax + Bu + B_d d with B_d = B[:,0]: the corrected target cancels d exactly.
  estimation::DisturbanceModel dist;
  dist.Bd = di().B().col(0);
  dist.Dd = Matrix::Zero(1, 1);
  dist.d_max = v1(0.05);
  SteadyStateTarget t(di(), Z(), {}, dist);
  const TargetResult& res = t.solve(v1(2.0), v1(0.04));
  ASSERT_EQ(res.status, Status::Optimal);
  EXPECT_TRUE(res.admissible);
  const Vector ss = di().A() * res.x_s + di().B() * res.u_s + dist.Bd * v1(0.04) - res.x_s;
  EXPECT_LT(ss.norm(), 1e-9);
  EXPECT_NEAR(res.y_s(0), 2.0, 1e-7);
  // Closed loop of the corrected MPC for tracking on the disturbed plant: y → r exactly.
  MpcForTracking mft(di(), Z(), {}, dist);
  Vector x = v2(0, 0);
  const Vector d = v1(0.04);
  for (int k = 0; k < 150; ++k) {
    const MpcForTrackingResult& r = mft.control(x, v1(2.0), d);
    ASSERT_EQ(r.status, Status::Optimal) << k;
    x = di().A() * x + di().B() * r.u + dist.Bd * d;
  }
  EXPECT_NEAR(x(0), 2.0, 1e-5);
  // The uncorrected controller leaves an offset on the same plant.
  MpcForTracking nominal(di(), Z());
  x = v2(0, 0);
  for (int k = 0; k < 150; ++k) {
    const MpcForTrackingResult& r = nominal.control(x, v1(2.0));
    x = di().A() * x + di().B() * r.u + dist.Bd * d;
  }
  EXPECT_GT(std::abs(x(0) - 2.0), 1e-3);
}

// Γ is one immutable object that several controllers share (computed once): the controllers
// built from a shared Γ act exactly as those that computed their own; a Γ of another design is
// rejected.
TEST(SharedInvariantSet, ReusedAcrossHorizonsAndControllersAndChecked) {
  TrackingMpcSettings s3;
  s3.horizon = 3;
  const TrackingMpc own3(di(), Z(), s3);
  const std::shared_ptr<const InvariantSetForTracking> gamma = own3.shared_invariant_set();
  ASSERT_TRUE(gamma);
  TrackingMpcSettings s10;
  s10.horizon = 10;
  TrackingMpc own10(di(), Z(), s10);
  s10.invariant_set = gamma;
  TrackingMpc shared10(di(), Z(), s10);
  EXPECT_EQ(shared10.shared_invariant_set().get(), gamma.get());  // the same object, not a copy
  EXPECT_EQ(shared10.invariant_set().gamma.num_constraints(),
            own10.invariant_set().gamma.num_constraints());
  MpcForTrackingSettings ms;
  MpcForTracking own_mft(di(), Z(), ms);
  ms.invariant_set = gamma;  // the MPC for tracking's Γ is the same set (same K, λ, Z)
  MpcForTracking shared_mft(di(), Z(), ms);
  Vector x = v2(2.91, -1.83);
  for (int k = 0; k < 40; ++k) {
    const Vector r = v1(k < 20 ? 4.5 : -2.0);
    const auto& a = own_mft.control(x, r);
    const auto& b = shared_mft.control(x, r);
    ASSERT_EQ(a.status, Status::Optimal);
    ASSERT_EQ(b.status, Status::Optimal);
    EXPECT_EQ((a.u - b.u).cwiseAbs().maxCoeff(), 0.0) << k;
    const auto& c = own10.control(x, r);
    const auto& d = shared10.control(x, r);
    EXPECT_EQ(c.status, d.status);
    EXPECT_EQ((c.u - d.u).cwiseAbs().maxCoeff(), 0.0) << k;
    x = di().A() * x + di().B() * a.u;
  }
  // Another λ, another constraint set: not the same Γ.
  TrackingMpcSettings other = s10;
  other.lambda = 0.95;
  expect_throw_naming([&] { TrackingMpc bad(di(), Z(), other); }, "settings.invariant_set");
  MpcForTrackingSettings wide;
  wide.invariant_set = gamma;
  expect_throw_naming(
      [&] { MpcForTracking bad(di(), Constraints::symmetric_box(2, 6.0, 2, 0.3), wide); },
      "settings.invariant_set");
}

// Issue 16 "Progress": a set-up says what it computes while it computes it (the CLI shows these
// lines on a terminal), down to the Gilbert–Tan iteration and LP of Γ.
TEST(SetUpProgress, StagesAndTheInvariantSetIterationsAreReported) {
  std::vector<std::string> lines;
  {
    const ProgressScope scope([&](const std::string& l) { lines.push_back(l); }, 0.0);
    MpcForTrackingSettings s;
    s.horizon = 3;
    const MpcForTracking ctl(di(), Z(), s);
  }
  auto seen = [&](const std::string& text) {
    for (const std::string& l : lines)
      if (l.find(text) != std::string::npos) return true;
    return false;
  };
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.front(), "MPC for tracking (N = 3)");
  EXPECT_TRUE(
      seen("MPC for tracking (N = 3) / Gamma, the invariant set for tracking (4 "
           "dimensions): iteration 1, LP 1 of "));
  EXPECT_TRUE(seen("removing redundant rows: LP 1 of "));
  EXPECT_TRUE(seen("MPC for tracking (N = 3) / condensing the QP"));
  EXPECT_TRUE(seen("MPC for tracking (N = 3) / setting up the QP solver"));
  // Without a scope nothing is collected and the controller is the same.
  const std::size_t before = lines.size();
  const MpcForTracking quiet(di(), Z(), MpcForTrackingSettings{});
  EXPECT_EQ(lines.size(), before);
}

// settings.terminal_constraints: Γ built for Z_f ⊆ Z is inside the maximal Γ of Z (an admissible
// invariant set for tracking, not the maximal one) and the controller stays feasible in closed
// loop; a Z_f that leaves Z is rejected.
TEST(TerminalConstraints, GammaOfASubsetIsInsideTheMaximalOneAndChecked) {
  MpcForTrackingSettings s;
  const MpcForTracking full(di(), Z(), s);
  s.terminal_constraints = Z();
  s.terminal_constraints.x_max *= 0.5;
  s.terminal_constraints.x_min *= 0.5;
  MpcForTracking inner(di(), Z(), s);
  const sets::Polyhedron& g_full = full.invariant_set().gamma;
  const sets::Polyhedron& g_inner = inner.invariant_set().gamma;
  EXPECT_TRUE(g_inner.is_subset_of(g_full));
  EXPECT_FALSE(g_full.is_subset_of(g_inner));
  Vector x = v2(2.91, -1.83);
  for (int k = 0; k < 40; ++k) {
    const auto& r = inner.control(x, v1(k < 20 ? 4.5 : -2.0));
    ASSERT_EQ(r.status, Status::Optimal) << k;
    x = di().A() * x + di().B() * r.u;
  }
  s.terminal_constraints = Constraints::symmetric_box(2, 6.0, 2, 0.3);  // beyond Z's x bounds
  expect_throw_naming([&] { MpcForTracking bad(di(), Z(), s); }, "settings.terminal_constraints");
}

// The controllers added with the interface are allocation-free in control() too.
TEST(RealTime, TargetLqrAndRedesignBankDoNotAllocate) {
  const Vector x0 = v2(2.91, -1.83);
  const Vector r1 = v1(-2.0), r2 = v1(4.5), bad = v1(std::numeric_limits<double>::quiet_NaN());
  TargetLqr lqr(di(), Z());
  EXPECT_EQ(allocations(x0, 500,
                        [&](int k, const Vector& x) -> const Vector& {
                          return lqr.control(x, k % 50 == 7 ? bad : (k < 250 ? r1 : r2)).u;
                        }),
            0u);
  RedesignedTrackingMpc bank(di(), Z(), {r1, r2}, {3, 10});
  EXPECT_EQ(allocations(x0, 500,
                        [&](int k, const Vector& x) -> const Vector& {
                          return bank.control(x, k % 50 == 7 ? bad : (k < 250 ? r1 : r2)).u;
                        }),
            0u);
}
