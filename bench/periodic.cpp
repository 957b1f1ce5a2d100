// Closed-loop timing of the MPC for tracking periodic references (PeriodicMpcForTracking, Limon
// et al. 2016) and the harmonic MPC (HarmonicMpcForTracking, Krupa et al.) on the seed's double
// integrator (|x|∞ <= 5, |u|∞ <= 0.3, y = x1; Q = R = I, S = 100 I, λ = 0.99, terminal equality)
// from x0 = (2.91, −1.4): a square wave between 4.5 and −2 and a sinusoid of amplitude 7 (beyond
// the state bound), period T = 20 (and T = 40 to show how each QP grows with T), N = 3 and 10.
//
// Each closed loop (10 periods) is run `reps` times from a reset controller (cold first solve,
// then hot starts, shifted working set). For every step the median over the repetitions is
// taken; we print the median over steps and the worst step (the slowest step's median), as in
// bench/mpc_for_tracking.cpp. Timed: the whole control() call (the affine maps of the QP's
// vectors, the shifted warm start and the dense active-set solve), with steady_clock around it.
// The reference window r(k..k+T−1) is read before the clock starts.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "step_timing.hpp"
#include "trackmpc/mpc.hpp"

using namespace trackmpc;
using namespace trackmpc::mpc;

namespace {

constexpr double kPi = 3.14159265358979323846;

model::LinearModel double_integrator() {
  Matrix A(2, 2), B(2, 2), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0, 0.5, 1, 0.5;
  C << 1, 0;
  return model::LinearModel(A, B, C);
}

Matrix reference(bool square, Index T) {
  Matrix r(1, T);
  for (Index j = 0; j < T; ++j) {
    r(0, j) = square ? (j < T / 2 ? 4.5 : -2.0) : 7.0 * std::sin(2.0 * kPi * j / T);
  }
  return r;
}

/// Times `reps` closed loops of `ctrl`; prints one line; returns the number of non-optimal
/// solves of the first repetition.
template <class Ctrl>
int run(Ctrl& ctrl, const char* label, bool square, Index T, int reps) {
  const model::LinearModel mdl = double_integrator();
  const Reference ref = Reference::sampled(reference(square, T), 1.0, 0.0, true);
  const Index steps = 10 * T;
  Matrix window(1, T);
  Vector x(2), tmp(2), x0(2);
  x0 << 2.91, -1.4;
  std::vector<std::vector<double>> t(static_cast<std::size_t>(steps));
  int failures = 0, iterations = 0, max_iterations = 0;
  double vp = 0.0;
  for (int rep = 0; rep < reps; ++rep) {
    ctrl.reset();
    x = x0;
    for (Index k = 0; k < steps; ++k) {
      ref.window(static_cast<double>(k), 1.0, window);
      const auto t0 = bench::Clock::now();
      const auto& res = ctrl.control(x, window);
      t[static_cast<std::size_t>(k)].push_back(bench::elapsed_us(t0, bench::Clock::now()));
      if (rep == 0) {
        failures += res.status != Status::Optimal;
        iterations += res.qp.iterations;
        max_iterations = std::max(max_iterations, res.qp.iterations);
        vp = res.offset_cost;
      }
      tmp.noalias() = mdl.A() * x;
      tmp.noalias() += mdl.B() * res.u;
      x = tmp;
    }
  }
  const bench::StepStats st = bench::step_stats(t);
  std::printf(
      "%-8s %-6s T=%-3ld N=%-3ld QP %3ld vars %2ld eq %4ld rows | control(): median %6.2f us, "
      "worst step %7.2f us (k=%3ld) | %d failures, %.2f mean / %d max iterations, final V %.6g\n",
      label, square ? "square" : "sine7", static_cast<long>(T), static_cast<long>(ctrl.horizon()),
      static_cast<long>(ctrl.qp_variables()), static_cast<long>(ctrl.qp_equalities()),
      static_cast<long>(ctrl.qp_constraints()), st.median, st.worst,
      static_cast<long>(st.worst_step), failures,
      static_cast<double>(iterations) / static_cast<double>(steps), max_iterations, vp);
  return failures;
}

int run_periodic(Index N, Index T, bool square, int reps) {
  PeriodicMpcSettings s;
  s.horizon = N;
  s.period = T;
  PeriodicMpcForTracking p(double_integrator(), Constraints::symmetric_box(2, 5.0, 2, 0.3), s);
  return run(p, "periodic", square, T, reps);
}

int run_harmonic(Index N, Index T, bool square, int reps) {
  HarmonicMpcSettings s;
  s.horizon = N;
  s.period = T;
  HarmonicMpcForTracking h(double_integrator(), Constraints::symmetric_box(2, 5.0, 2, 0.3), s);
  return run(h, "harmonic", square, T, reps);
}

}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"Periodic and harmonic MPC for tracking", "bench_periodic"};
  int reps = 100;
  std::string only;
  trackmpc::bench::add_count(app, "repetitions", reps, "closed-loop repetitions");
  app.add_option("case", only, "run only the cases whose name contains this");
  CLI11_PARSE(app, argc, argv);
  // Optional second argument "periodic" or "harmonic": only that controller (for profiling).
  int failures = 0;
  for (const Index T : {Index{20}, Index{40}}) {
    for (const Index N : {Index{3}, Index{10}}) {
      if (only != "harmonic") {
        for (const bool square : {true, false}) failures += run_periodic(N, T, square, reps);
      }
      if (only != "periodic") failures += run_harmonic(N, T, false, reps);
    }
  }
  std::printf("%d non-optimal solves\n", failures);
  return failures == 0 ? 0 : 1;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_periodic", bench_main, argc, argv);
}
