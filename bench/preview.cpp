// Closed-loop timing of the previewed MPC for tracking (issue 13, part 3) on the shared
// `quad_hover` model (../shared/bench/qp/quad_hover.json: the linearised quadcopter of OSQP's MPC
// example, 12 states, 4 inputs, T_s = 0.1 s) following a circle of radius 1 m in the (x, y)
// plane (states 3, 4) at z = 0.5 m (state 5), period 100 samples (10 s): y = (x, y, z).
//
// Controller: MpcForTracking with the terminal equality x(N) = x_s (Γ of a 12-state model is not
// needed to time the solve), N = 10, Q = the file's Q plus 1e-2 on its zero diagonal entries
// (MpcForTracking needs Q > 0), R = the file's R, the file's bounds with ±10 on the states it
// leaves unbounded (the MPC needs a bounded Z), λ = 0.99, the default offset cost (100·P).
// With preview: the window r(k..k+N) in the stage cost with Q_preview = 100·I; without: only the
// constant r(k) (the controller sees a piecewise-constant reference).
//
// Each closed loop (300 steps, 3 laps) is run `reps` times from a reset controller. For every step
// the median over the repetitions is taken; we print the median over steps and the worst step
// (the slowest step's median), as bench/periodic.cpp does; plus the RMS position error of the
// last lap. Timed: the whole control() call; the reference window is read before the clock.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "qp_problems.hpp"
#include "step_timing.hpp"
#include "trackmpc/mpc.hpp"

using namespace trackmpc;
using namespace trackmpc::mpc;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr Index kPeriod = 100, kSteps = 300, kHorizon = 10;

struct Setup {
  model::LinearModel model;
  Constraints Z;
  Matrix Q, R;
};

Setup quad_hover() {
  const bench::ClosedLoopProblem p = bench::load_closed_loop_problem(
      std::string(TRACKMPC_SHARED_DIR) + "/bench/qp/quad_hover.json");
  Matrix C = Matrix::Zero(3, p.n);
  for (Index i = 0; i < 3; ++i) C(i, 3 + i) = 1.0;
  Setup s{model::LinearModel(p.A, p.B, C), Constraints::symmetric_box(p.n, 10.0, p.m, 1.0), p.Q,
          Matrix()};
  const qp::OcpQp& ocp = p.ocp;
  s.R = 0.5 * ocp.R[0];  // the loader doubles the weights (J has no 1/2)
  s.Q = 0.5 * ocp.Q[1];
  for (Index i = 0; i < p.n; ++i) {
    if (s.Q(i, i) == 0.0) s.Q(i, i) = 1e-2;
    const double lo = ocp.x_lb[1](i), hi = ocp.x_ub[1](i);
    if (std::isfinite(lo)) s.Z.x_min(i) = lo;
    if (std::isfinite(hi)) s.Z.x_max(i) = hi;
  }
  s.Z.u_min = ocp.u_lb[0];
  s.Z.u_max = ocp.u_ub[0];
  return s;
}

Matrix circle() {
  Matrix r(3, kPeriod);
  for (Index j = 0; j < kPeriod; ++j) {
    const double a = 2.0 * kPi * static_cast<double>(j) / static_cast<double>(kPeriod);
    r(0, j) = std::cos(a);
    r(1, j) = std::sin(a);
    r(2, j) = 0.5;
  }
  return r;
}

int run(const Setup& s, bool preview, int reps) {
  MpcForTrackingSettings ms;
  ms.horizon = kHorizon;
  ms.terminal = TerminalKind::Equality;
  ms.Q = s.Q;
  ms.R = s.R;
  if (preview) {
    ms.preview = kHorizon;
    ms.Q_preview = 100.0 * Matrix::Identity(3, 3);
  }
  MpcForTracking mpc(s.model, s.Z, ms);
  const Reference ref = Reference::sampled(circle(), 1.0, 0.0, true);
  Matrix window(3, kHorizon + 1);
  const Index cols = preview ? kHorizon + 1 : 1;
  Vector x(s.model.n()), tmp(s.model.n());
  std::vector<std::vector<double>> t(static_cast<std::size_t>(kSteps));
  int failures = 0, iterations = 0, max_iterations = 0;
  double sq = 0.0;
  for (int rep = 0; rep < reps; ++rep) {
    mpc.reset();
    x.setZero();
    for (Index k = 0; k < kSteps; ++k) {
      ref.window(static_cast<double>(k), 1.0, window);
      const auto t0 = bench::Clock::now();
      const auto& res = mpc.control(x, window.leftCols(cols), Vector());
      t[static_cast<std::size_t>(k)].push_back(bench::elapsed_us(t0, bench::Clock::now()));
      if (rep == 0) {
        failures += res.status != Status::Optimal;
        iterations += res.qp.iterations;
        max_iterations = std::max(max_iterations, res.qp.iterations);
        if (k >= kSteps - kPeriod) sq += (s.model.C() * x - window.col(0)).squaredNorm();
      }
      tmp.noalias() = s.model.A() * x;
      tmp.noalias() += s.model.B() * res.u;
      x = tmp;
    }
  }
  const bench::StepStats st = bench::step_stats(t);
  std::printf(
      "quad_hover circle  %-10s N=%ld QP %3ld vars %4ld rows | control(): median %7.2f us, worst "
      "step %8.2f us (k=%3ld) | %d failures, %.2f mean / %d max iterations | last-lap RMS "
      "position error %.4f m\n",
      preview ? "preview" : "no preview", static_cast<long>(kHorizon),
      static_cast<long>(mpc.qp_variables()), static_cast<long>(mpc.qp_constraints()), st.median,
      st.worst, static_cast<long>(st.worst_step), failures,
      static_cast<double>(iterations) / static_cast<double>(kSteps), max_iterations,
      std::sqrt(sq / static_cast<double>(kPeriod)));
  return failures;
}

}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"Previewed MPC for tracking on quad_hover", "bench_preview"};
  int reps = 50;
  trackmpc::bench::add_count(app, "repetitions", reps, "closed-loop repetitions");
  CLI11_PARSE(app, argc, argv);
  const Setup s = quad_hover();
  int failures = 0;
  for (const bool preview : {false, true}) failures += run(s, preview, reps);
  std::printf("%d non-optimal solves\n", failures);
  return failures == 0 ? 0 : 1;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_preview", bench_main, argc, argv);
}
