// PeriodicMpcForTracking (Limon et al., IEEE TAC 61(4) 2016): recursive feasibility under
// arbitrary reference changes, convergence to the V_p-optimal admissible periodic trajectory
// (computed here by an independent QP over all states and inputs of one period), exact tracking
// of reachable references, the seed's double integrator with a square wave and an unreachable
// sinusoid, offset-free correction, the real-time contract and bad inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "mpc_test_systems.hpp"
#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/qp/dense_solver.hpp"

using namespace trackmpc;
using namespace trackmpc::mpc;

namespace {
constexpr double kPi = 3.14159265358979323846;

// The double integrator of the brief, one input: A = [1 1; 0 1], B = [0; 1], y = x1.
model::LinearModel di1() {
  Matrix A(2, 2), B(2, 1), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0, 1;
  C << 1, 0;
  return model::LinearModel(A, B, C);
}
Constraints Z1() {
  return Constraints::symmetric_box(2, 5.0, 1, 0.3);
}
Constraints Z2() {
  return test::seed_constraints();
}

PeriodicMpcSettings settings(Index N, Index T) {
  PeriodicMpcSettings s;
  s.horizon = N;
  s.period = T;
  return s;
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

// The optimal admissible periodic trajectory, computed independently of the controller: all
// states and inputs of one period as variables w = (x(0..T−1), u(0..T−1)), the dynamics
// x((j+1) mod T) = A x(j) + B u(j) + w_d as T·n equalities, λZ as variable bounds (boxes only),
//   min Σ_j ‖C x(j) + D u(j) + v_d − r(j)‖²_S + ε‖w‖²   (ε: the solver needs H ≻ 0).
struct OptimalCycle {
  Matrix x, u, y;  // n x T, m x T, p x T
  double vp = 0.0;
};
OptimalCycle optimal_cycle(const model::LinearModel& mdl, const Constraints& Z, double lambda,
                           const Matrix& S, const Matrix& r, const Vector& wd = Vector(),
                           const Vector& vd = Vector(), bool expect_optimal = true) {
  const Index n = mdl.n(), m = mdl.m(), p = mdl.p(), T = r.cols();
  const Index nw = T * (n + m);
  const Constraints Zl = Z.scaled(lambda);
  qp::DenseQp qp(nw, T * n, 0);
  auto xi = [&](Index j) { return j * n; };
  auto ui = [&](Index j) { return T * n + j * m; };
  qp.H.setZero();
  qp.g.setZero();
  qp.A_eq.setZero();
  qp.b_eq.setZero();
  for (Index j = 0; j < T; ++j) {
    Matrix Ey = Matrix::Zero(p, nw);
    Ey.middleCols(xi(j), n) = mdl.C();
    Ey.middleCols(ui(j), m) = mdl.D();
    Vector c = -r.col(j);
    if (vd.size() > 0) c += vd;
    qp.H += 2.0 * Ey.transpose() * S * Ey;
    qp.g += 2.0 * Ey.transpose() * S * c;
    const Index row = ((j + 1) % T) * n;
    qp.A_eq.block(row, xi((j + 1) % T), n, n) += Matrix::Identity(n, n);
    qp.A_eq.block(row, xi(j), n, n) -= mdl.A();
    qp.A_eq.block(row, ui(j), n, m) -= mdl.B();
    if (wd.size() > 0) qp.b_eq.segment(row, n) = wd;
    qp.z_lb.segment(xi(j), n) = Zl.x_min;
    qp.z_ub.segment(xi(j), n) = Zl.x_max;
    qp.z_lb.segment(ui(j), m) = Zl.u_min;
    qp.z_ub.segment(ui(j), m) = Zl.u_max;
  }
  // The exact penalty ρ‖A_eq w − b_eq‖² (zero on the feasible set) conditions H; ε = 1e-10
  // keeps it definite where the outputs leave the trajectory free (two-input system).
  const double rho = qp.H.diagonal().maxCoeff();
  qp.H += 2.0 * rho * qp.A_eq.transpose() * qp.A_eq;
  qp.g -= 2.0 * rho * qp.A_eq.transpose() * qp.b_eq;
  qp.H.diagonal().array() += 2e-10;
  qp::QpSettings qs;
  qs.max_iterations = 5000;
  qp::DenseActiveSetSolver solver(qp, qs);
  const Status st = solver.solve(qp);
  if (expect_optimal) {
    EXPECT_EQ(st, Status::Optimal);
  }
  const Vector& w = solver.solution().z;
  OptimalCycle out{Matrix(n, T), Matrix(m, T), Matrix(p, T), 0.0};
  for (Index j = 0; j < T; ++j) {
    out.x.col(j) = w.segment(xi(j), n);
    out.u.col(j) = w.segment(ui(j), m);
    out.y.col(j) = mdl.C() * out.x.col(j) + mdl.D() * out.u.col(j);
    if (vd.size() > 0) out.y.col(j) += vd;
    const Vector e = out.y.col(j) - r.col(j);
    out.vp += e.dot(S * e);
  }
  return out;
}

// One period of r rotated by `shift` samples: column j = r((j + shift) mod T).
Matrix rotate(const Matrix& r, Index shift) {
  const Index T = r.cols();
  Matrix out(r.rows(), T);
  for (Index j = 0; j < T; ++j) out.col(j) = r.col(((j + shift) % T + T) % T);
  return out;
}

Matrix square_wave(Index T, double high, double low) {
  Matrix r(1, T);
  for (Index j = 0; j < T; ++j) r(0, j) = j < T / 2 ? high : low;
  return r;
}
Matrix sinusoid(Index T, double amplitude) {
  Matrix r(1, T);
  for (Index j = 0; j < T; ++j) r(0, j) = amplitude * std::sin(2.0 * kPi * j / T);
  return r;
}

// Closed loop x⁺ = Ax + B(u + u_dist) with the reference window read from `ref` at t = k.
template <class Controller = PeriodicMpcForTracking>
struct Loop {
  const model::LinearModel& mdl;
  Controller& mpc;
  Reference ref;
  Vector x;
  Vector u_dist;
  Vector d_hat;
  Matrix window;
  Index k = 0;

  Loop(const model::LinearModel& model, Controller& c, Reference r, Vector x0)
      : mdl(model),
        mpc(c),
        ref(std::move(r)),
        x(std::move(x0)),
        window(model.p(), c.preview() + 1) {}

  const auto& step() {
    ref.window(static_cast<double>(k), 1.0, window);
    const auto& res = mpc.control(x, window, d_hat);
    Vector u = res.u;
    if (u_dist.size() > 0) u += u_dist;
    x = mdl.A() * x + mdl.B() * u;
    ++k;
    return res;
  }
};

bool in_box(const Vector& v, const Vector& lo, const Vector& hi, double tol) {
  return (v.array() >= lo.array() - tol).all() && (v.array() <= hi.array() + tol).all();
}
}  // namespace

TEST(PeriodicMpc, SettingsAreValidatedByName) {
  const model::LinearModel m = di1();
  expect_throw_naming([&] { PeriodicMpcForTracking(m, Z1(), settings(5, 0)); }, "settings.period");
  expect_throw_naming([&] { PeriodicMpcForTracking(m, Z1(), settings(0, 20)); },
                      "settings.horizon");
  PeriodicMpcSettings s = settings(5, 20);
  s.lambda = 1.0;
  expect_throw_naming([&] { PeriodicMpcForTracking(m, Z1(), s); }, "settings.lambda");
  s = settings(5, 20);
  s.S = -Matrix::Identity(1, 1);
  expect_throw_naming([&] { PeriodicMpcForTracking(m, Z1(), s); }, "settings.S");
  s = settings(5, 20);
  s.Q = Matrix::Identity(3, 3);
  expect_throw_naming([&] { PeriodicMpcForTracking(m, Z1(), s); }, "settings.Q");
  s = settings(5, 20);
  s.R = Matrix::Zero(1, 1);
  expect_throw_naming([&] { PeriodicMpcForTracking(m, Z1(), s); }, "settings.R");
  expect_throw_naming([&] { PeriodicMpcForTracking(m, Z2(), settings(5, 20)); }, "constraints");
  estimation::DisturbanceModel dm;
  dm.Bd = Matrix::Ones(3, 1);
  dm.Dd = Matrix::Zero(1, 1);
  expect_throw_naming([&] { PeriodicMpcForTracking(m, Z1(), settings(5, 20), dm); },
                      "disturbance.Bd");
}

TEST(PeriodicMpc, QpSizesAndInterface) {
  const model::LinearModel m = test::double_integrator();
  PeriodicMpcForTracking mpc(m, Z2(), settings(5, 20));
  EXPECT_STREQ(mpc.name(), "periodic_mpc_for_tracking");
  EXPECT_EQ(mpc.preview(), 19);
  EXPECT_EQ(mpc.period(), 20);
  EXPECT_EQ(mpc.horizon(), 5);
  // N·m + n + T·m − 2n variables (the 2n equalities substituted out: u(N−1) and u_r(T−1),
  // whose bounds become 2n rows), no equality; (N−1)·n + T·n box rows + 2n.
  EXPECT_EQ(mpc.qp_variables(), 5 * 2 + 2 + 20 * 2 - 4);
  EXPECT_EQ(mpc.qp_equalities(), 0);
  EXPECT_EQ(mpc.qp_constraints(), 4 * 2 + 20 * 2 + 4);
  PeriodicMpcSettings kept = settings(5, 20);
  kept.eliminate_equalities = false;
  PeriodicMpcForTracking rows(m, Z2(), kept);
  EXPECT_EQ(rows.qp_variables(), 5 * 2 + 2 + 20 * 2);
  EXPECT_EQ(rows.qp_equalities(), 4);
  EXPECT_EQ(rows.qp_constraints(), 4 * 2 + 20 * 2);
  EXPECT_EQ(mpc.settings().S(0, 0), 100.0);
  // The 2-input system leaves directions of u_r(j), j >= N, invisible: H is regularised.
  EXPECT_GT(mpc.regularisation(), 0.0);
  PeriodicMpcForTracking single(di1(), Z1(), settings(5, 20));
  // One input: u(N−1), u(N−2) and u_r(T−1), u_r(T−2) are eliminated.
  EXPECT_EQ(single.qp_variables(), 5 + 2 + 20 - 4);
  EXPECT_EQ(single.qp_constraints(), 4 * 2 + 20 * 2 + 4);
  EXPECT_EQ(single.regularisation(), 0.0);
}

// Recursive feasibility under any change of the reference: a new random period (values in
// [−8, 8], beyond the state bound) and a random phase jump every 3–12 samples, 600 samples,
// for both double integrators: every sample Optimal, Z held.
TEST(PeriodicMpc, FeasibleAtEverySampleUnderRandomReferenceChanges) {
  const Index T = 20;
  std::mt19937_64 rng(2016);
  int samples = 0, changes = 0;
  for (int sys = 0; sys < 2; ++sys) {
    const model::LinearModel m = sys == 0 ? di1() : test::double_integrator();
    const Constraints Z = sys == 0 ? Z1() : Z2();
    PeriodicMpcForTracking mpc(m, Z, settings(sys == 0 ? 3 : 5, T));
    Vector x = test::vec({3.0, -0.5});
    Matrix window(1, T), period(1, T);
    Index phase = 0, next_change = 0;
    for (int k = 0; k < 600; ++k) {
      if (k == next_change) {
        for (Index j = 0; j < T; ++j) period(0, j) = test::uniform(rng, -8.0, 8.0);
        phase = std::uniform_int_distribution<int>(0, static_cast<int>(T) - 1)(rng);
        next_change += std::uniform_int_distribution<int>(3, 12)(rng);
        ++changes;
      }
      window = rotate(period, phase + k);
      const PeriodicMpcResult& res = mpc.control(x, window);
      ASSERT_EQ(res.status, Status::Optimal) << "system " << sys << " sample " << k;
      ASSERT_TRUE(in_box(res.u, Z.u_min, Z.u_max, 1e-9));
      for (Index j = 0; j < T; ++j) {
        ASSERT_TRUE(Z.scaled(0.99).contains(res.x_r.col(j), res.u_r.col(j), 1e-8));
      }
      x = m.A() * x + m.B() * res.u;
      ASSERT_TRUE(in_box(x, Z.x_min, Z.x_max, 1e-8)) << "sample " << k;
      ++samples;
    }
  }
  std::printf("[periodic] %d samples, %d reference changes: all Optimal, Z held\n", samples,
              changes);
}

// Convergence to the optimal reachable periodic trajectory: for a fixed reference (partly
// outside the state bound), the artificial trajectory and the plant's state converge to the
// argmin of V_p over admissible periodic trajectories, computed by optimal_cycle().
TEST(PeriodicMpc, ConvergesToTheOptimalAdmissiblePeriodicTrajectory) {
  const Index T = 12;
  const model::LinearModel m = di1();
  Matrix r(1, T);
  for (Index j = 0; j < T; ++j) r(0, j) = 1.0 + 6.0 * std::sin(2.0 * kPi * j / T) + (j % 3) * 0.5;
  PeriodicMpcForTracking mpc(m, Z1(), settings(4, T));
  const OptimalCycle opt = optimal_cycle(m, Z1(), 0.99, mpc.settings().S, r);
  Loop<> loop(m, mpc, Reference::sampled(r, 1.0, 0.0, true), test::vec({-4.0, 1.0}));
  double x_err = 0.0, xr_err = 0.0;
  for (int k = 0; k < 400; ++k) {
    const Index phase = loop.k % T;
    const Vector x = loop.x;
    const PeriodicMpcResult& res = loop.step();
    ASSERT_EQ(res.status, Status::Optimal);
    if (k < 300) continue;
    x_err = std::max(x_err, (x - opt.x.col(phase)).cwiseAbs().maxCoeff());
    const Matrix shifted = rotate(opt.x, phase);
    xr_err = std::max(xr_err, (res.x_r - shifted).cwiseAbs().maxCoeff());
    EXPECT_NEAR(res.offset_cost, opt.vp, 1e-6 * std::max(1.0, opt.vp));
  }
  std::printf(
      "[periodic] V_p* = %.9g; over samples 300..399 max |x − x*| = %.2e, "
      "max |x_r − x*| = %.2e\n",
      opt.vp, x_err, xr_err);
  EXPECT_LT(x_err, 1e-5);
  EXPECT_LT(xr_err, 1e-5);
}

// A periodic trajectory of the model inside λZ (y = 2 sin(2πj/20), x2 = Δy, u = Δx2) is
// tracked exactly: the output error → 0 (and V_p → 0), for both double integrators.
TEST(PeriodicMpc, ReachableReferenceIsTrackedExactly) {
  const Index T = 20;
  Matrix r = sinusoid(T, 2.0);
  // The reference is a trajectory of the one-input model within λZ (checked).
  const model::LinearModel m1 = di1();
  for (Index j = 0; j < T; ++j) {
    const double x2 = r(0, (j + 1) % T) - r(0, j);
    const double x2n = r(0, (j + 2) % T) - r(0, (j + 1) % T);
    ASSERT_LE(std::abs(x2n - x2), 0.99 * 0.3);
  }
  for (int sys = 0; sys < 2; ++sys) {
    const model::LinearModel m = sys == 0 ? m1 : test::double_integrator();
    PeriodicMpcForTracking mpc(m, sys == 0 ? Z1() : Z2(), settings(5, T));
    Loop<> loop(m, mpc, Reference::sampled(r, 1.0, 0.0, true), test::vec({4.0, 0.0}));
    double err = 0.0, vp = 0.0;
    for (int k = 0; k < 300; ++k) {
      const double rk = r(0, loop.k % T);
      const double y = (m.C() * loop.x)(0);
      const PeriodicMpcResult& res = loop.step();
      ASSERT_EQ(res.status, Status::Optimal);
      if (k >= 250) {
        err = std::max(err, std::abs(y - rk));
        vp = std::max(vp, res.offset_cost);
      }
    }
    std::printf(
        "[periodic] reachable sinusoid, system %d: max |y − r| over 250..299 = %.2e, "
        "V_p = %.2e\n",
        sys, err, vp);
    EXPECT_LT(err, 1e-6);
    EXPECT_LT(vp, 1e-8);
  }
}

// The seed's double integrator (two inputs, as in mpc_test_systems.hpp, and the one-input
// variant): a square wave between 4.5 and −2 and a sinusoid of amplitude 7 (beyond |x1| <= 5),
// period 20. The loop converges to a limit cycle (x(k+T) = x(k)) whose V_p equals the optimum
// computed separately and whose outputs are the optimal cycle's.
TEST(PeriodicMpc, SeedDoubleIntegratorLimitCycles) {
  const Index T = 20;
  const Matrix refs[2] = {square_wave(T, 4.5, -2.0), sinusoid(T, 7.0)};
  const char* names[2] = {"square wave 4.5/-2", "sinusoid amplitude 7"};
  for (int sys = 0; sys < 2; ++sys) {
    const model::LinearModel m = sys == 0 ? test::double_integrator() : di1();
    const Constraints Z = sys == 0 ? Z2() : Z1();
    for (int c = 0; c < 2; ++c) {
      PeriodicMpcForTracking mpc(m, Z, settings(5, T));
      const OptimalCycle opt = optimal_cycle(m, Z, 0.99, mpc.settings().S, refs[c]);
      Loop<> loop(m, mpc, Reference::sampled(refs[c], 1.0, 0.0, true), test::vec({2.91, -1.4}));
      Matrix xs(2, 8 * T);
      double vp = 0.0, y_err = 0.0, yr_err = 0.0;
      for (Index k = 0; k < 8 * T; ++k) {
        xs.col(k) = loop.x;
        const double y = (m.C() * loop.x)(0);
        const PeriodicMpcResult& res = loop.step();
        ASSERT_EQ(res.status, Status::Optimal);
        if (k < 7 * T) continue;
        vp = res.offset_cost;
        y_err = std::max(y_err, std::abs(y - opt.y(0, k % T)));
        yr_err = std::max(yr_err, (res.y_r - rotate(opt.y, k % T)).cwiseAbs().maxCoeff());
      }
      const double cycle = (xs.rightCols(T) - xs.middleCols(6 * T, T)).cwiseAbs().maxCoeff();
      std::printf(
          "[periodic] %s, %s: limit-cycle V_p = %.9g, optimum V_p* = %.9g, "
          "|x(k+T) − x(k)| = %.1e, max |y − y*| = %.1e, max |y_r − y*| = %.1e\n",
          sys == 0 ? "seed DI (2 inputs)" : "DI (1 input)", names[c], vp, opt.vp, cycle, y_err,
          yr_err);
      EXPECT_NEAR(vp, opt.vp, 1e-5 * opt.vp);
      EXPECT_LT(cycle, 1e-5);
      EXPECT_LT(y_err, 1e-5);
      EXPECT_LT(yr_err, 1e-5);
      EXPECT_GT(opt.vp, 1.0);  // neither reference is reachable
    }
  }
}

// Zero heap allocations over 1000 control() calls (a changing periodic reference, with and
// without a disturbance model), including bad calls (NaN state, NaN reference, too few
// columns, wrong row count, wrong-size d̂) and reset().
TEST(PeriodicMpc, ControlIsAllocationFree) {
  const Index T = 20;
  const model::LinearModel m = test::double_integrator();
  estimation::DisturbanceModel dm = estimation::input_disturbance(m, {0});
  PeriodicMpcForTracking nominal(m, Z2(), settings(5, T));
  PeriodicMpcForTracking corrected(m, Z2(), settings(5, T), dm);
  const Reference ref = Reference::sampled(square_wave(T, 4.5, -2.0), 1.0, 0.0, true);
  Matrix window(1, T), short_window(1, T - 1), wrong_rows(2, T);
  short_window.setZero();
  wrong_rows.setZero();
  Vector x = test::vec({2.91, -1.4}), xn(2), nan_x = test::vec({std::nan(""), 0.0});
  const Vector d = test::vec({0.01}), bad_d = test::vec({0.0, 0.0});
  Matrix nan_window(1, T);
  nan_window.setConstant(std::numeric_limits<double>::quiet_NaN());
  std::size_t count = 0;
  int optimal = 0;
  {
    test::AllocationCounter counter;
    for (int k = 0; k < 1000; ++k) {
      ref.window(static_cast<double>(k), 1.0, window);
      PeriodicMpcForTracking& c = k % 2 == 0 ? nominal : corrected;
      const PeriodicMpcResult& res = k % 2 == 0 ? c.control(x, window) : c.control(x, window, d);
      optimal += res.status == Status::Optimal ? 1 : 0;
      xn.noalias() = m.A() * x;
      xn.noalias() += m.B() * res.u;
      x = xn;
      if (k % 97 == 0) {
        c.control(nan_x, window);
        c.control(x, nan_window);
        c.control(x, short_window);
        c.control(x, wrong_rows);
        corrected.control(x, window, bad_d);
      }
      if (k == 500) c.reset();
    }
    count = counter.count();
  }
  EXPECT_EQ(count, 0u);
  EXPECT_EQ(optimal, 1000);
}

// Invalid input gives InvalidInput and the fallback: the shifted plan while it lasts, then the
// terminal law about the shifted artificial trajectory (clipped); a NaN state the steady input
// u_r; a state outside the box PrimalInfeasible. Every fallback input is finite and in the box.
TEST(PeriodicMpc, InvalidInputGivesStatusAndFallback) {
  const Index T = 20, N = 5;
  const model::LinearModel m = di1();
  PeriodicMpcForTracking mpc(m, Z1(), settings(N, T));
  const Matrix r = square_wave(T, 4.5, -2.0);
  Vector x = test::vec({2.91, -1.4});
  for (Index k = 0; k < 60; ++k) {
    const PeriodicMpcResult& res = mpc.control(x, rotate(r, k));
    ASSERT_EQ(res.status, Status::Optimal);
    x = m.A() * x + m.B() * res.u;
  }
  const Matrix plan = mpc.result().u_pred;
  const Matrix x_r = mpc.result().x_r, u_r = mpc.result().u_r;
  Matrix bad = rotate(r, 60);
  bad(0, 7) = std::nan("");
  for (Index a = 1; a < N; ++a) {
    const PeriodicMpcResult& res = mpc.control(x, bad);
    EXPECT_EQ(res.status, Status::InvalidInput);
    EXPECT_EQ(res.fallback, Fallback::ShiftedPlan);
    EXPECT_EQ(res.plan_age, a);
    EXPECT_DOUBLE_EQ(res.u(0), plan(0, a));
    // The artificial trajectory moves on with time: x_r(j) ← x_r(j + a).
    EXPECT_TRUE(res.x_r.col(0).isApprox(x_r.col(a), 1e-14));
    EXPECT_TRUE(res.u_s.isApprox(u_r.col(a), 1e-14));
  }
  const PeriodicMpcResult& law = mpc.control(x, r.leftCols(T - 1));  // too few columns
  EXPECT_EQ(law.status, Status::InvalidInput);
  EXPECT_EQ(law.fallback, Fallback::TerminalLaw);
  const Vector expect_u = mpc.settings().K * (x - x_r.col(N)) + u_r.col(N);
  EXPECT_NEAR(law.u(0), std::clamp(expect_u(0), -0.3, 0.3), 1e-12);
  const PeriodicMpcResult& nan_x = mpc.control(test::vec({std::nan(""), 0.0}), r);
  EXPECT_EQ(nan_x.status, Status::InvalidInput);
  EXPECT_EQ(nan_x.fallback, Fallback::SteadyInput);
  EXPECT_TRUE(nan_x.u.allFinite());
  const PeriodicMpcResult& outside = mpc.control(test::vec({5.5, 0.0}), r);
  EXPECT_EQ(outside.status, Status::PrimalInfeasible);
  EXPECT_LE(std::abs(outside.u(0)), 0.3);
  EXPECT_EQ(mpc.control(x, r, test::vec({1.0})).status, Status::InvalidInput);  // no d model
  // After the failures the controller recovers.
  EXPECT_EQ(mpc.control(x, rotate(r, 60 + N + 2)).status, Status::Optimal);
}

// Offset-free correction (the seed's (10)–(11)): the plant has a constant input disturbance
// d = 0.05. With d̂ = d the prediction and the artificial trajectory use x⁺ = Ax + Bu + B_d d̂
// and the reachable sinusoid is tracked exactly; with d̂ = 0 an error remains. The corrected
// limit cycle's V_p is the optimum of the disturbed model's periodic trajectories.
TEST(PeriodicMpc, DisturbanceCorrectionRemovesTheOffset) {
  const Index T = 20;
  const model::LinearModel m = di1();
  estimation::DisturbanceModel dm = estimation::input_disturbance(m, {0});
  const Vector d = test::vec({0.05});
  const Matrix refs[2] = {sinusoid(T, 2.0), square_wave(T, 4.5, -2.0)};
  for (int c = 0; c < 2; ++c) {
    double err[2] = {0.0, 0.0}, vp = 0.0;
    for (int corrected = 0; corrected < 2; ++corrected) {
      PeriodicMpcForTracking mpc(m, Z1(), settings(5, T),
                                 corrected ? dm : estimation::DisturbanceModel{});
      Loop<> loop(m, mpc, Reference::sampled(refs[c], 1.0, 0.0, true), test::vec({0.0, 0.0}));
      loop.u_dist = d;
      if (corrected) loop.d_hat = d;
      for (int k = 0; k < 300; ++k) {
        const double y = loop.x(0), rk = refs[c](0, loop.k % T);
        const PeriodicMpcResult& res = loop.step();
        // The nominal predictions are wrong: its recursive feasibility is not guaranteed.
        if (corrected) {
          ASSERT_EQ(res.status, Status::Optimal) << "sample " << k;
        }
        if (k >= 250) err[corrected] = std::max(err[corrected], std::abs(y - rk));
        vp = res.offset_cost;
      }
    }
    const OptimalCycle opt =
        optimal_cycle(m, Z1(), 0.99, 100.0 * Matrix::Identity(1, 1), refs[c], m.B() * d);
    std::printf(
        "[periodic] input disturbance 0.05, %s: max |y − r| nominal %.3g, corrected %.3g; "
        "corrected V_p = %.9g, optimum %.9g\n",
        c == 0 ? "reachable sinusoid" : "square wave", err[0], err[1], vp, opt.vp);
    EXPECT_NEAR(vp, opt.vp, 1e-6 * std::max(1.0, opt.vp));
    if (c == 0) {
      EXPECT_LT(err[1], 1e-6);
      EXPECT_GT(err[0], 1e-2);
    }
  }
}

// The shifted warm start changes only the solver's starting working set: the optimal costs
// are the same with and without it (and the inputs, for the one-input system whose QP is
// strictly convex); the iteration counts are printed and the shifted start must need fewer.
TEST(PeriodicMpc, ShiftedWarmStartGivesTheSameSolution) {
  const Index T = 20;
  PeriodicMpcSettings with = settings(5, T), without = settings(5, T);
  without.shift_warm_start = false;
  const Matrix refs[2] = {square_wave(T, 4.5, -2.0), sinusoid(T, 7.0)};
  for (int c = 0; c < 4; ++c) {
    const bool two = c < 2;
    const model::LinearModel m = two ? test::double_integrator() : di1();
    const Constraints Z = two ? Z2() : Z1();
    PeriodicMpcForTracking a(m, Z, with), b(m, Z, without);
    Vector x = test::vec({2.91, -1.4});
    long it_a = 0, it_b = 0, it_a_late = 0, it_b_late = 0;
    double du = 0.0, dv = 0.0;
    for (Index k = 0; k < 200; ++k) {
      const Matrix w = rotate(refs[c % 2], k);
      const PeriodicMpcResult& ra = a.control(x, w);
      const PeriodicMpcResult& rb = b.control(x, w);
      ASSERT_EQ(ra.status, Status::Optimal);
      ASSERT_EQ(rb.status, Status::Optimal);
      du = std::max(du, (ra.u - rb.u).cwiseAbs().maxCoeff());
      dv = std::max(dv, std::abs(ra.cost - rb.cost) / std::max(1.0, rb.cost));
      it_a += ra.qp.iterations;
      it_b += rb.qp.iterations;
      if (k >= 100) {
        it_a_late += ra.qp.iterations;
        it_b_late += rb.qp.iterations;
      }
      x = m.A() * x + m.B() * ra.u;
    }
    std::printf(
        "[periodic] %s, %s: iterations per sample, shifted warm start %.2f (samples "
        "100..199: %.2f), unshifted %.2f (%.2f); max |Δu| = %.1e, max relative ΔV = "
        "%.1e\n",
        two ? "seed DI" : "DI 1 input", c % 2 == 0 ? "square wave" : "sinusoid 7", it_a / 200.0,
        it_a_late / 100.0, it_b / 200.0, it_b_late / 100.0, du, dv);
    EXPECT_LT(dv, 1e-9);
    if (!two) {
      EXPECT_LT(du, 1e-8);
    }
    EXPECT_LT(it_a, it_b);
  }
}

// Substituting the periodicity and terminal equalities out of the QP changes neither the
// controls nor the reported costs: the two formulations at the same states (the closed loop of
// the first, each hot-started from its own previous solve) on the seed's two-input double
// integrator (regularised QP), the one-input double integrator (strictly convex) and seeded random
// systems, square wave and sinusoid, N = 3 and 10 (and 1 for the double integrators). Printed:
// the largest differences.
TEST(PeriodicMpc, EliminatedEqualitiesGiveTheSameClosedLoop) {
  const Index T = 20;
  std::vector<test::RandomCase> systems = {{test::double_integrator(), Z2()}, {di1(), Z1()}};
  std::mt19937_64 rng(21);
  while (systems.size() < 6) {
    test::RandomCase rc = test::random_case(rng);
    PeriodicMpcSettings probe = settings(3, T);
    probe.eliminate_equalities = false;
    if (PeriodicMpcForTracking(rc.model, rc.Z, probe).regularisation() == 0.0) {
      systems.push_back(rc);
    }
  }
  double worst_u = 0.0, worst_v = 0.0, seed_u = 0.0, seed_ur = 0.0;
  for (std::size_t c = 0; c < systems.size(); ++c) {
    const model::LinearModel& m = systems[c].model;
    const Constraints& Z = systems[c].Z;
    Matrix refs[2] = {square_wave(T, 4.5, -2.0), sinusoid(T, 7.0)};
    if (c >= 2) {
      for (Matrix& r : refs) r = (Matrix::Ones(m.p(), 1) * r.row(0)) * 0.5;
    }
    // N = 1 (the double integrators): for the one-input system the terminal equality needs a
    // column of x_r(0) too. (At N = 1 the random system 5's QP is nearly flat: costs agree to
    // 2e-15, u_r only to 6e-7 whatever the solver's tolerance.)
    for (const Index N : {Index{1}, Index{3}, Index{10}}) {
      if (N == 1 && c >= 2) continue;
      for (int w = 0; w < 2; ++w) {
        PeriodicMpcSettings s = settings(N, T), s_rows = settings(N, T);
        s_rows.eliminate_equalities = false;
        PeriodicMpcForTracking a(m, Z, s), b(m, Z, s_rows);
        EXPECT_EQ(a.qp_variables(), b.qp_variables() - 2 * m.n());
        Vector x = Vector::Zero(m.n());  // random systems from the origin
        if (c < 2) x = test::vec({2.91, -1.4});
        double du = 0.0, dur = 0.0, dv = 0.0;
        for (Index k = 0; k < 150; ++k) {
          const Matrix window = rotate(refs[w], k);
          const PeriodicMpcResult& ra = a.control(x, window);
          const PeriodicMpcResult& rb = b.control(x, window);
          ASSERT_EQ(ra.status, Status::Optimal) << "system " << c << " sample " << k;
          ASSERT_EQ(rb.status, Status::Optimal) << "system " << c << " sample " << k;
          du = std::max(du, (ra.u - rb.u).cwiseAbs().maxCoeff());
          dur = std::max(dur, (ra.u_r - rb.u_r).cwiseAbs().maxCoeff());
          dv = std::max(dv, std::abs(ra.cost - rb.cost) / std::max(1.0, rb.cost));
          dv = std::max(dv,
                        std::abs(ra.offset_cost - rb.offset_cost) / std::max(1.0, rb.offset_cost));
          x = m.A() * x + m.B() * ra.u;
        }
        // A QP strictly convex only through its regularisation (cond(H) ~ 1e12: the seed's
        // two-input system; a random one at N = 1): its inputs agree to the solver's tolerance
        // (the same formulation with and without the shifted warm start differs by ~3e-6, see
        // above), its costs to rounding.
        if (b.regularisation() > 0.0) {
          EXPECT_LT(du, 1e-4) << "system " << c << " N " << N << " reference " << w;
          seed_u = std::max(seed_u, du);
          seed_ur = std::max(seed_ur, dur);
        } else {
          EXPECT_LT(std::max(du, dur), 1e-8) << "system " << c << " N " << N << " reference " << w;
          worst_u = std::max(worst_u, std::max(du, dur));
        }
        EXPECT_LT(dv, 1e-9) << "system " << c << " N " << N << " reference " << w;
        worst_v = std::max(worst_v, dv);
      }
    }
  }
  std::printf(
      "[periodic] equalities substituted out vs kept as rows, 6 systems x N = (1,) 3, 10 x 2 "
      "references, 150 samples: strictly convex QPs max |Δu|, |Δu_r| = %.1e (regularised QPs: "
      "|Δu| %.1e, |Δu_r| %.1e), max relative ΔV, ΔV_p = %.1e\n",
      worst_u, seed_u, seed_ur, worst_v);
}

// ---- HarmonicMpcForTracking (Krupa et al., arXiv 2004.07810, 2310.16723) ----

namespace {
HarmonicMpcSettings hsettings(Index N, Index T) {
  HarmonicMpcSettings s;
  s.horizon = N;
  s.period = T;
  return s;
}

// The optimal admissible harmonic, computed independently of the controller: variables
// θ = (x_e, x_sin, x_cos, u_e, u_sin, u_cos), (H1) as 3n equalities, for every box bound of λZ
// on component i of (x; u) the M rows  f·(±e_i) + cos θ_k s_i + sin θ_k c_i <= f·(±bound)  with
// f = cos(π/M) (inner polygon, as the controller) or f = 1 (the circumscribed polygon, which
// contains the exact cone: a lower bound on the exact HMPC optimum).
double harmonic_optimum(const model::LinearModel& mdl, const Constraints& Z, double lambda,
                        const Matrix& S, const Matrix& r, Index M, bool inner) {
  const Index n = mdl.n(), m = mdl.m(), p = mdl.p(), T = r.cols(), nv = n + m;
  const double omega = 2.0 * kPi / static_cast<double>(T);
  const Constraints Zl = Z.scaled(lambda);
  Vector lo(nv), hi(nv);
  lo << Zl.x_min, Zl.u_min;
  hi << Zl.x_max, Zl.u_max;
  // θ = (e, s, c) with e, s, c ∈ R^{n+m} (the (x; u) parts).
  qp::DenseQp qp(3 * nv, 3 * n, 2 * nv * M);
  qp.H.setZero();
  qp.g.setZero();
  qp.A_eq.setZero();
  qp.b_eq.setZero();
  qp.C.setZero();
  qp.c_lb.setConstant(-qp::kInf);
  qp.z_lb.setConstant(-qp::kInf);
  qp.z_ub.setConstant(qp::kInf);
  const Matrix I = Matrix::Identity(n, n);
  const double co = std::cos(omega), si = std::sin(omega);
  auto blk = [&](Index row, Index part, const Matrix& Mx, const Matrix& Mu) {
    qp.A_eq.block(row, part * nv, n, n) += Mx;
    qp.A_eq.block(row, part * nv + n, n, m) += Mu;
  };
  blk(0, 0, mdl.A() - I, mdl.B());
  blk(n, 1, co * I - mdl.A(), -mdl.B());
  blk(n, 2, -si * I, Matrix::Zero(n, m));
  blk(2 * n, 1, si * I, Matrix::Zero(n, m));
  blk(2 * n, 2, co * I - mdl.A(), -mdl.B());
  const double f = inner ? std::cos(kPi / static_cast<double>(M)) : 1.0;
  Index row = 0;
  for (Index i = 0; i < nv; ++i) {
    for (int side = 0; side < 2; ++side) {
      const double sg = side == 0 ? 1.0 : -1.0, b = side == 0 ? hi(i) : -lo(i);
      for (Index k = 0; k < M; ++k, ++row) {
        const double th = 2.0 * kPi * static_cast<double>(k) / static_cast<double>(M);
        qp.C(row, i) = f * sg;
        qp.C(row, nv + i) = std::cos(th);
        qp.C(row, 2 * nv + i) = std::sin(th);
        qp.c_ub(row) = f * b;
      }
    }
  }
  Matrix Cv(p, nv);
  Cv << mdl.C(), mdl.D();
  for (Index j = 0; j < T; ++j) {
    const double t = omega * static_cast<double>(j);
    Matrix Ey = Matrix::Zero(p, 3 * nv);
    Ey.middleCols(0, nv) = Cv;
    Ey.middleCols(nv, nv) = std::sin(t) * Cv;
    Ey.middleCols(2 * nv, nv) = std::cos(t) * Cv;
    qp.H += 2.0 * Ey.transpose() * S * Ey;
    qp.g -= 2.0 * Ey.transpose() * S * r.col(j);
  }
  qp.H += 2.0 * qp.H.diagonal().maxCoeff() * qp.A_eq.transpose() * qp.A_eq;
  qp.H.diagonal().array() += 2e-6;
  qp::QpSettings qs;
  qs.max_iterations = 5000;
  qp::DenseActiveSetSolver solver(qp, qs);
  EXPECT_EQ(solver.solve(qp), Status::Optimal);
  const Vector& th = solver.solution().z;
  double v = 0.0;
  for (Index j = 0; j < T; ++j) {
    const double t = omega * static_cast<double>(j);
    const Vector y = Cv * (th.segment(0, nv) + std::sin(t) * th.segment(nv, nv) +
                           std::cos(t) * th.segment(2 * nv, nv));
    const Vector e = y - r.col(j);
    v += e.dot(S * e);
  }
  return v;
}

// The harmonic of a result at phase t (radians).
void harmonic_at(const HarmonicMpcResult& res, double t, Vector& x, Vector& u) {
  x = res.x_e + std::sin(t) * res.x_sin + std::cos(t) * res.x_cos;
  u = res.u_e + std::sin(t) * res.u_sin + std::cos(t) * res.u_cos;
}
}  // namespace

TEST(HarmonicMpc, SettingsAndQpSizes) {
  const model::LinearModel m = test::double_integrator();
  expect_throw_naming([&] { HarmonicMpcForTracking(m, Z2(), hsettings(5, 2)); }, "settings.period");
  HarmonicMpcSettings s = hsettings(5, 20);
  s.facets = 30;
  expect_throw_naming([&] { HarmonicMpcForTracking(m, Z2(), s); }, "settings.facets");
  s.facets = 0;
  s.lambda = 0.0;
  expect_throw_naming([&] { HarmonicMpcForTracking(m, Z2(), s); }, "settings.lambda");
  expect_throw_naming([&] { HarmonicMpcForTracking(m, Z1(), hsettings(5, 20)); }, "constraints");
  HarmonicMpcForTracking h20(m, Z2(), hsettings(5, 20)), h40(m, Z2(), hsettings(5, 40));
  EXPECT_STREQ(h20.name(), "harmonic_mpc_for_tracking");
  EXPECT_EQ(h20.preview(), 19);
  EXPECT_EQ(h20.facets(), 20);
  EXPECT_EQ(HarmonicMpcForTracking(m, Z2(), hsettings(5, 5)).facets(), 20);
  EXPECT_EQ(HarmonicMpcForTracking(m, Z2(), hsettings(5, 3)).facets(), 18);
  // N·m + 3(n+m) − 4n variables whatever T (the 4n equalities substituted out: u(N−1) and
  // u_e, u_sin, u_cos); (N−1)n + M·2(n+m) rows + the m bound rows of u(N−1).
  EXPECT_EQ(h20.qp_variables(), 5 * 2 + 3 * 4 - 8);
  EXPECT_EQ(h40.qp_variables(), h20.qp_variables());
  EXPECT_EQ(h20.qp_equalities(), 0);
  EXPECT_EQ(h20.qp_constraints(), 4 * 2 + 20 * 8 + 2);
  EXPECT_EQ(h40.qp_constraints(), 4 * 2 + 40 * 8 + 2);
  HarmonicMpcSettings kept = hsettings(5, 20);
  kept.eliminate_equalities = false;
  HarmonicMpcForTracking rows(m, Z2(), kept);
  EXPECT_EQ(rows.qp_variables(), 5 * 2 + 3 * 4);
  EXPECT_EQ(rows.qp_equalities(), 8);
  EXPECT_EQ(rows.qp_constraints(), 4 * 2 + 20 * 8);
}

// As PeriodicMpc.EliminatedEqualitiesGiveTheSameClosedLoop for the HMPC: the 4n equalities
// substituted out or kept as rows, at the same states, on both double integrators.
TEST(HarmonicMpc, EliminatedEqualitiesGiveTheSameClosedLoop) {
  const Index T = 20;
  const Matrix refs[2] = {square_wave(T, 4.5, -2.0), sinusoid(T, 7.0)};
  double worst_u = 0.0, worst_v = 0.0;
  for (int sys = 0; sys < 2; ++sys) {
    const model::LinearModel m = sys == 0 ? test::double_integrator() : di1();
    const Constraints Z = sys == 0 ? Z2() : Z1();
    for (const Index N : {Index{3}, Index{10}}) {
      for (int w = 0; w < 2; ++w) {
        HarmonicMpcSettings s_rows = hsettings(N, T);
        s_rows.eliminate_equalities = false;
        HarmonicMpcForTracking a(m, Z, hsettings(N, T)), b(m, Z, s_rows);
        EXPECT_EQ(a.qp_variables(), b.qp_variables() - 4 * m.n());
        Vector x = test::vec({2.91, -1.4});
        double du = 0.0, dv = 0.0;
        for (Index k = 0; k < 150; ++k) {
          const Matrix window = rotate(refs[w], k);
          const HarmonicMpcResult& ra = a.control(x, window);
          const HarmonicMpcResult& rb = b.control(x, window);
          ASSERT_EQ(ra.status, Status::Optimal) << "system " << sys << " sample " << k;
          ASSERT_EQ(rb.status, Status::Optimal) << "system " << sys << " sample " << k;
          du = std::max(du, (ra.u - rb.u).cwiseAbs().maxCoeff());
          dv = std::max(dv, std::abs(ra.cost - rb.cost) / std::max(1.0, rb.cost));
          x = m.A() * x + m.B() * ra.u;
        }
        // Two different QPs, each solved to the dense solver's relative residual tolerances
        // (1e-9): their solutions differ by up to the conditioning times that. Measured: max
        // |Δu| 2.2e-8 and relative ΔV 2.9e-8 (6.5e-9 and 8.2e-9 with the session-9 solver,
        // whose H⁻¹ was formed by substitutions; with both tolerances at 1e-10 that solver gave
        // 2.8e-8 and 3.7e-8, so the spread is the problems' conditioning, not the tolerance).
        EXPECT_LT(du, 1e-7) << "system " << sys << " N " << N << " reference " << w;
        EXPECT_LT(dv, 1e-7) << "system " << sys << " N " << N << " reference " << w;
        worst_u = std::max(worst_u, du);
        worst_v = std::max(worst_v, dv);
      }
    }
  }
  std::printf(
      "[harmonic] equalities substituted out vs kept as rows, 2 systems x N = 3, 10 x 2 "
      "references, 150 samples: max |Δu| = %.1e, max relative ΔV = %.1e\n",
      worst_u, worst_v);
}

// Recursive feasibility under random references and phase jumps (as for the periodic MPC):
// every sample Optimal, Z held, and the harmonic inside λZ at 8T phases of its period.
TEST(HarmonicMpc, FeasibleAtEverySampleUnderRandomReferenceChanges) {
  const Index T = 20;
  std::mt19937_64 rng(2310);
  int samples = 0;
  Vector xh(2), uh;
  for (int sys = 0; sys < 2; ++sys) {
    const model::LinearModel m = sys == 0 ? di1() : test::double_integrator();
    const Constraints Z = sys == 0 ? Z1() : Z2();
    const Constraints Zl = Z.scaled(0.99);
    HarmonicMpcForTracking mpc(m, Z, hsettings(5, T));
    Vector x = test::vec({3.0, -0.5});
    Matrix period(1, T);
    Index phase = 0, next_change = 0;
    for (int k = 0; k < 600; ++k) {
      if (k == next_change) {
        for (Index j = 0; j < T; ++j) period(0, j) = test::uniform(rng, -8.0, 8.0);
        phase = std::uniform_int_distribution<int>(0, static_cast<int>(T) - 1)(rng);
        next_change += std::uniform_int_distribution<int>(3, 12)(rng);
      }
      const HarmonicMpcResult& res = mpc.control(x, rotate(period, phase + k));
      ASSERT_EQ(res.status, Status::Optimal) << "system " << sys << " sample " << k;
      for (Index i = 0; i < 8 * T; ++i) {
        harmonic_at(res, 2.0 * kPi * static_cast<double>(i) / (8.0 * T), xh, uh);
        ASSERT_TRUE(Zl.contains(xh, uh, 1e-8)) << "sample " << k;
      }
      x = m.A() * x + m.B() * res.u;
      ASSERT_TRUE(in_box(x, Z.x_min, Z.x_max, 1e-8)) << "sample " << k;
      ++samples;
    }
  }
  std::printf("[harmonic] %d samples under random references: all Optimal, Z held\n", samples);
}

// Reachable sinusoid tracked exactly; for the square wave and the amplitude-7 sinusoid the loop
// reaches a limit cycle whose V_h equals the independently computed harmonic optimum (same
// polygon), bounded below by the circumscribed polygon's optimum and by the periodic MPC's V_p*
// (harmonics are periodic trajectories).
TEST(HarmonicMpc, ConvergesToTheOptimalAdmissibleHarmonic) {
  const Index T = 20;
  const Matrix refs[3] = {sinusoid(T, 2.0), square_wave(T, 4.5, -2.0), sinusoid(T, 7.0)};
  const char* names[3] = {"reachable sinusoid", "square wave 4.5/-2", "sinusoid amplitude 7"};
  for (int sys = 0; sys < 2; ++sys) {
    const model::LinearModel m = sys == 0 ? test::double_integrator() : di1();
    const Constraints Z = sys == 0 ? Z2() : Z1();
    for (int c = 0; c < 3; ++c) {
      HarmonicMpcForTracking mpc(m, Z, hsettings(5, T));
      PeriodicMpcForTracking periodic(m, Z, settings(5, T));
      const double vh_inner =
          harmonic_optimum(m, Z, 0.99, mpc.settings().S, refs[c], mpc.facets(), true);
      const double vh_outer =
          harmonic_optimum(m, Z, 0.99, mpc.settings().S, refs[c], mpc.facets(), false);
      const double vp = optimal_cycle(m, Z, 0.99, mpc.settings().S, refs[c]).vp;
      Loop<HarmonicMpcForTracking> loop(m, mpc, Reference::sampled(refs[c], 1.0, 0.0, true),
                                        test::vec({2.91, -1.4}));
      Matrix xs(2, 10 * T);
      double vh = 0.0, err = 0.0;
      for (Index k = 0; k < 10 * T; ++k) {
        xs.col(k) = loop.x;
        const double y = (m.C() * loop.x)(0), rk = refs[c](0, k % T);
        const HarmonicMpcResult& res = loop.step();
        ASSERT_EQ(res.status, Status::Optimal);
        vh = res.offset_cost;
        if (k >= 9 * T) err = std::max(err, std::abs(y - rk));
      }
      const double cycle = (xs.rightCols(T) - xs.middleCols(8 * T, T)).cwiseAbs().maxCoeff();
      std::printf(
          "[harmonic] %s, %s: limit-cycle V_h = %.9g, harmonic optimum %.9g (circumscribed "
          "polygon %.9g), periodic V_p* = %.9g; |x(k+T) − x(k)| = %.1e, max |y − r| = "
          "%.2e; QP %ld variables (periodic %ld)\n",
          sys == 0 ? "seed DI (2 inputs)" : "DI (1 input)", names[c], vh, vh_inner, vh_outer, vp,
          cycle, err, static_cast<long>(mpc.qp_variables()),
          static_cast<long>(periodic.qp_variables()));
      EXPECT_NEAR(vh, vh_inner, 1e-6 * std::max(1.0, vh_inner));
      EXPECT_LE(vh_outer, vh + 1e-6 * std::max(1.0, vh));
      EXPECT_LE(vp, vh_outer + 1e-6 * std::max(1.0, vh));
      EXPECT_LT(cycle, 1e-5);
      if (c == 0) {
        EXPECT_LT(err, 1e-5);
      }
    }
  }
}

// Zero allocations over 1000 calls (bad calls included); InvalidInput gives the shifted plan,
// then the terminal law about the harmonic rotated by ω per sample.
TEST(HarmonicMpc, AllocationFreeAndFallbacks) {
  const Index T = 20, N = 5;
  const model::LinearModel m = test::double_integrator();
  HarmonicMpcForTracking mpc(m, Z2(), hsettings(N, T));
  const Reference ref = Reference::sampled(sinusoid(T, 7.0), 1.0, 0.0, true);
  Matrix window(1, T), short_window = Matrix::Zero(1, T - 1);
  Vector x = test::vec({2.91, -1.4}), xn(2), nan_x = test::vec({std::nan(""), 0.0});
  std::size_t count = 0;
  int optimal = 0;
  {
    test::AllocationCounter counter;
    for (int k = 0; k < 1000; ++k) {
      ref.window(static_cast<double>(k), 1.0, window);
      const HarmonicMpcResult& res = mpc.control(x, window);
      optimal += res.status == Status::Optimal ? 1 : 0;
      xn.noalias() = m.A() * x;
      xn.noalias() += m.B() * res.u;
      x = xn;
      if (k % 97 == 0) {
        mpc.control(nan_x, window);
        mpc.control(x, short_window);
      }
    }
    count = counter.count();
  }
  EXPECT_EQ(count, 0u);
  EXPECT_EQ(optimal, 1000);
  ref.window(1000.0, 1.0, window);
  const HarmonicMpcResult& ok = mpc.control(x, window);
  ASSERT_EQ(ok.status, Status::Optimal);
  const Matrix plan = ok.u_pred;
  Vector x_next(2), u_next;
  harmonic_at(ok, 2.0 * kPi / T, x_next, u_next);
  const HarmonicMpcResult& bad = mpc.control(x, short_window);
  EXPECT_EQ(bad.status, Status::InvalidInput);
  EXPECT_EQ(bad.fallback, Fallback::ShiftedPlan);
  EXPECT_TRUE(bad.u.isApprox(plan.col(1), 1e-14));
  EXPECT_TRUE(bad.x_s.isApprox(x_next, 1e-12));  // the harmonic one sample on
  for (Index a = 2; a < N; ++a) mpc.control(x, short_window);
  const HarmonicMpcResult& law = mpc.control(x, short_window);
  EXPECT_EQ(law.fallback, Fallback::TerminalLaw);
  EXPECT_TRUE(in_box(law.u, Z2().u_min, Z2().u_max, 0.0));
}

// Random stabilisable systems (mpc_test_systems.hpp: n <= 4, m <= 2, p <= m, spectral radius up
// to 1.2, random boxes), T = 8, N = 6, from x = 0 (feasible: the zero trajectory), 300 samples
// under a random reference changing every 5–15 samples, then 400 under a fixed one.
// Strictly convex QPs (no regularisation needed, here every p = m system): every sample Optimal
// and the limit cycle's V_p equals the separately computed optimum. The others (p < m: the
// outputs leave the periodic trajectory free, reg·‖z‖² makes H ≈ 1e12-conditioned) are only
// counted: the dense solver fails on some samples there (documented in docs/mpc.md).
TEST(PeriodicMpc, RandomSystemsFeasibleAndConvergent) {
  std::mt19937_64 rng(13);
  const Index T = 8;
  int convex = 0, singular = 0, steps = 0, singular_failures = 0, singular_off = 0;
  double worst = 0.0;
  for (int c = 0; c < 20; ++c) {
    const test::RandomCase rc = test::random_case(rng);
    const model::LinearModel& m = rc.model;
    PeriodicMpcForTracking mpc(m, rc.Z, settings(6, T));
    const bool strictly_convex = mpc.regularisation() == 0.0;
    Vector x = Vector::Zero(m.n());
    Matrix period(m.p(), T);
    int next = 0;
    double vp = 0.0;
    for (int k = 0; k < 700; ++k) {
      if (k == next && k < 300) {
        for (Index i = 0; i < period.size(); ++i) period.data()[i] = test::uniform(rng, -8.0, 8.0);
        next += std::uniform_int_distribution<int>(5, 15)(rng);
      }
      const PeriodicMpcResult& res = mpc.control(x, rotate(period, k));
      if (strictly_convex) {
        ASSERT_EQ(res.status, Status::Optimal) << "system " << c << " sample " << k;
        ++steps;
      } else if (res.status != Status::Optimal) {
        ++singular_failures;
      }
      x = m.A() * x + m.B() * res.u;
      ASSERT_TRUE(in_box(x, rc.Z.x_min, rc.Z.x_max, 1e-7)) << "system " << c << " sample " << k;
      vp = res.offset_cost;
    }
    const double opt = optimal_cycle(m, rc.Z, 0.99, mpc.settings().S, rotate(period, 700), Vector(),
                                     Vector(), strictly_convex)
                           .vp;
    const double rel = std::abs(vp - opt) / std::max(1.0, opt);
    if (strictly_convex) {
      worst = std::max(worst, rel);
      EXPECT_NEAR(vp, opt, 1e-6 * std::max(1.0, opt)) << "system " << c;
      ++convex;
    } else {
      ++singular;
      singular_off += rel > 1e-6 ? 1 : 0;
    }
  }
  std::printf(
      "[periodic] random systems: %d strictly convex, %d samples all Optimal, limit-cycle "
      "V_p vs optimum worst relative difference %.1e; %d regularised (p < m): %d samples "
      "not Optimal, %d limit cycles off the optimum by > 1e-6\n",
      convex, steps, worst, singular, singular_failures, singular_off);
  EXPECT_GE(convex, 10);
}
