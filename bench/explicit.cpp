// Explicit MPC (qp::ExplicitQp, issue 17 part 4) against the online QP on the shared MPC-for-
// tracking problems di_track (N = 3) and, with argument "all", di_track_N10: the multiparametric
// solution over p = (x, r) ∈ [−5, 5]² × [−6, 6] is computed at set-up (regions, memory and set-up
// time printed), then the file's closed loop (60 steps) is run `reps` times with u(0) from
// ExplicitQp::evaluate and, in the same loop, from the hot-started DenseActiveSetSolver on the
// condensed QP (the bench_qp_closed_loop solver). Per step the median over the repetitions;
// printed: the median over steps and the worst step, for each. Also the worst evaluate() over
// 100 000 random parameters of the box (each the fastest of 5 calls, which removes preemptions;
// point location's worst case is the cell with the most candidates).
// Timed with steady_clock around evaluate() and around solve() (the condensed vectors are filled
// before the clock starts in both cases).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "qp_problems.hpp"
#include "step_timing.hpp"
#include "trackmpc/mpc/explicit_mpc.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/explicit_qp.hpp"

using namespace trackmpc;
using bench::Clock;

namespace {

int run(const std::string& name, int reps) {
  bench::ClosedLoopProblem pr = bench::load_closed_loop_problem(std::string(TRACKMPC_SHARED_DIR) +
                                                                "/bench/qp/" + name + ".json");
  qp::DenseQp dense;
  qp::Condenser condenser(pr.ocp, dense);
  const Index n = pr.n, m = pr.m;
  auto fill = [&](const Vector& p, qp::DenseQp& d) {
    pr.reference[0] = p.tail(1);
    pr.set_sample(p.head(n), 0);
    condenser.update(pr.ocp, d);
  };
  const std::vector<Vector> refs = pr.reference;
  Vector lo(n + 1), hi(n + 1);
  lo << -5, -5, -6;
  hi << 5, 5, 6;
  const auto t0 = Clock::now();
  const qp::ParametricQp pqp = qp::ParametricQp::from_dense(dense, n + 1, fill, lo, hi);
  const qp::ExplicitQp ex(pqp);
  const double setup_ms = bench::elapsed_us(t0, Clock::now()) / 1000.0;
  const qp::ExplicitQpStats& s = ex.stats();
  qp::DenseActiveSetSolver solver(dense);
  std::vector<std::vector<double>> te(static_cast<std::size_t>(pr.steps)), tq = te;
  Vector p(n + 1), u(m), x(n);
  int fallbacks = 0, failures = 0;
  double worst_diff = 0.0;
  for (int rep = 0; rep < reps; ++rep) {
    solver.reset_warm_start();
    x = pr.x_init;
    for (int k = 0; k < pr.steps; ++k) {
      p << x, refs[static_cast<std::size_t>(k)];
      fill(p, dense);
      const auto a = Clock::now();
      const Status es = ex.evaluate(p, u);
      const auto b = Clock::now();
      const Status qs = solver.solve(dense);
      const auto c = Clock::now();
      te[static_cast<std::size_t>(k)].push_back(bench::elapsed_us(a, b));
      tq[static_cast<std::size_t>(k)].push_back(bench::elapsed_us(b, c));
      if (qs != Status::Optimal) ++failures;
      if (es != Status::Optimal) {
        ++fallbacks;
        u = solver.solution().z.head(m);
      }
      worst_diff = std::max(worst_diff, (u - solver.solution().z.head(m)).cwiseAbs().maxCoeff());
      x = pr.A * x + pr.B * u;
    }
  }
  const bench::StepStats se = bench::step_stats(te), sq = bench::step_stats(tq);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(-5.0, 5.0), ur(-6.0, 6.0);
  double worst_eval = 0.0;  // per p the fastest of 5 calls (preemptions removed), then the max
  for (int i = 0; i < 100000; ++i) {
    p << ux(rng), ux(rng), ur(rng);
    double best = 1e300;
    for (int r = 0; r < 5; ++r) {
      const auto a = Clock::now();
      ex.evaluate(p, u);
      best = std::min(best, bench::elapsed_us(a, Clock::now()));
    }
    worst_eval = std::max(worst_eval, best);
  }
  std::printf(
      "%-13s explicit: %ld regions, %zu bytes, set-up %.1f ms (%ld QP solves), grid %ld cells, "
      "<= %ld candidates | closed loop %d steps x %d reps: evaluate() median %.3f us, worst step "
      "%.3f us; QP (dense active set, hot) median %.3f us, worst step %.3f us | max |u_explicit - "
      "u_QP| %.1e, %d fallbacks, %d QP failures | worst evaluate() over 1e5 random p %.3f us\n",
      name.c_str(), static_cast<long>(s.regions), s.memory_bytes, setup_ms,
      static_cast<long>(s.qp_solves), static_cast<long>(s.grid_cells),
      static_cast<long>(s.max_candidates), pr.steps, reps, se.median, se.worst, sq.median, sq.worst,
      worst_diff, fallbacks, failures, worst_eval);
  return failures + (worst_diff > 1e-9 ? 1 : 0);
}

// The controllers: mpc::ExplicitMpcForTracking::control() against MpcForTracking::control() on
// the seed's double integrator (N = 3, terminal equality, the seed's offset cost ℓ_t), the whole
// call timed, the same closed loop (x0 = (2.91, −1.4), r = 4.5 then −2, 60 steps).
int run_controllers(int reps) {
  Matrix A(2, 2), B(2, 2), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0, 0.5, 1, 0.5;
  C << 1, 0;
  const model::LinearModel mdl(A, B, C);
  const mpc::Constraints Z = mpc::Constraints::symmetric_box(2, 5.0, 2, 0.3);
  mpc::MpcForTrackingSettings s;
  s.horizon = 3;
  s.terminal = mpc::TerminalKind::Equality;
  s.offset = mpc::OffsetCost::OutputQuadratic;
  mpc::ExplicitMpcSettings es;
  es.r_min = Vector::Constant(1, -6.0);
  es.r_max = Vector::Constant(1, 6.0);
  mpc::ExplicitMpcForTracking ex(mpc::MpcForTracking(mdl, Z, s), es);
  mpc::MpcForTracking on(mdl, Z, s);
  std::vector<std::vector<double>> te(60), to = te;
  int from_qp = 0;
  for (int rep = 0; rep < reps; ++rep) {
    on.reset();
    Vector x(2);
    x << 2.91, -1.4;
    for (int k = 0; k < 60; ++k) {
      const Matrix r = Matrix::Constant(1, 1, k < 30 ? 4.5 : -2.0);
      const auto a = Clock::now();
      const auto& e = ex.control(x, r);
      const auto b = Clock::now();
      const auto& o = on.control(x, r);
      const auto c = Clock::now();
      te[static_cast<std::size_t>(k)].push_back(bench::elapsed_us(a, b));
      to[static_cast<std::size_t>(k)].push_back(bench::elapsed_us(b, c));
      from_qp += e.from_qp ? 1 : 0;
      (void)o;
      x = mdl.A() * x + mdl.B() * e.u;
    }
  }
  const bench::StepStats se = bench::step_stats(te), so = bench::step_stats(to);
  std::printf(
      "controllers, seed DI N = 3: ExplicitMpcForTracking::control() median %.3f us, "
      "worst step %.3f us (%d of %d calls from the QP); MpcForTracking::control() median "
      "%.3f us, worst step %.3f us\n",
      se.median, se.worst, from_qp, 60 * reps, so.median, so.worst);
  return 0;
}

}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"Explicit MPC against the dense QP on di_track", "bench_explicit"};
  int reps = 200;
  std::string mode;
  trackmpc::bench::add_count(app, "repetitions", reps, "closed-loop repetitions");
  app.add_option("mode", mode, "all: every shared problem")->check(CLI::IsMember({"all"}));
  CLI11_PARSE(app, argc, argv);
  const bool all = mode == "all";
  int bad = run("di_track", reps);
  bad += run_controllers(reps);
  if (all) bad += run("di_track_N10", reps);
  return bad == 0 ? 0 : 1;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_explicit", bench_main, argc, argv);
}
