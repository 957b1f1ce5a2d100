// Condensed vs sparse (issue 17 part 3): the models of two shared closed-loop problems
// (/work/shared/bench/qp, built by bench/qp_problems.hpp) posed again at longer horizons N, and
// their closed loops solved by
//   dense   the hot-started dense active set on the condensed QP, plain or pre-stabilised as the
//           controllers' Auto picks (condition estimate of the plain Hessian above 1e8), and
//   sparse  qp::RiccatiIpm on the OcpQp itself, warm-started with the shifted previous solution
//           (as the controllers' riccati_ipm backend).
// The plant follows the dense solution, so both solve the same QP at every step. Per step the
// solve is repeated `reps` times (the dense one from the same hot start each time) and the median
// is kept; printed: median over steps, worst step (µs), set-up (µs: condensing, the condition
// estimate, pre-stabilising and the solver's set-up, vs the IPM's set-up), the memory of the
// condensed QP (the controllers' estimate, docs/mpc.md "Sizes", and the bytes of H and C actually
// held), and the largest |u_dense − u_sparse| over the loop. Only solve() (and the recovery of u
// when pre-stabilised) is timed.
//
// Usage: bench_qp_crossover [reps=5] [steps=30] [N ...]   (default N = 50 100 200 400 600)
// The environment variable CROSSOVER_ONLY=<di_track_N100|quad_hover_N100> keeps one model.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "mpc/auto_choice.hpp"
#include "mpc/common.hpp"
#include "qp_problems.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/riccati_ipm.hpp"

namespace {

using namespace trackmpc;
using Clock = std::chrono::steady_clock;

double us_since(Clock::time_point a) {
  return std::chrono::duration<double, std::micro>(Clock::now() - a).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

struct Timing {
  std::vector<double> step_us;
  double setup_us = 0.0;
  int max_it = 0, failures = 0;
  double median() const { return ::median(step_us); }
  double worst() const { return *std::max_element(step_us.begin(), step_us.end()); }
};

// The dense path: plain or pre-stabilised condensing (Auto's rule) and the active set.
struct DensePath {
  qp::DenseQp dense;
  qp::OcpQp ocp_v;
  qp::Prestabiliser pre;
  qp::Condenser condenser;
  std::unique_ptr<qp::DenseActiveSetSolver> solver;
  bool prestabilised = false;
  double condition = 0.0, pre_condition = 0.0;
  Vector u;

  explicit DensePath(const qp::OcpQp& ocp) {
    condenser = qp::Condenser(ocp, dense);
    condition = qp::condition_estimate(dense.H);
    prestabilised = condition > mpc::detail::kAutoCondition;  // the controllers' rule
    if (prestabilised) {
      pre = qp::Prestabiliser(ocp, ocp_v);
      condenser = qp::Condenser(ocp_v, dense);
      pre_condition = qp::condition_estimate(dense.H);
    }
    solver = std::make_unique<qp::DenseActiveSetSolver>(dense);
    u = Vector::Zero(dense.nz());
  }
  double held_bytes() const { return 8.0 * static_cast<double>(dense.H.size() + dense.C.size()); }
  // The data of this sample (untimed), then the timed solve.
  void load(const qp::OcpQp& ocp) {
    if (prestabilised) pre.update(ocp, ocp_v);
    condenser.update(prestabilised ? ocp_v : ocp, dense);
  }
  Status solve(const qp::OcpQp& ocp) {
    const Status st = solver->solve(dense);
    if (prestabilised) {
      pre.recover(ocp, condenser, solver->solution().z, u);
    } else {
      u = solver->solution().z;
    }
    return st;
  }
};

struct Result {
  Timing dense, sparse;
  bool prestabilised = false;
  double condition = 0.0, pre_condition = 0.0, estimate_bytes = 0.0, held_bytes = 0.0, max_du = 0.0;
  long nz = 0, rows = 0;
};

// One closed loop of `steps` steps of the problem `p` with both paths.
Result run(bench::ClosedLoopProblem& p, int reps, int steps) {
  Result r;
  auto t0 = Clock::now();
  DensePath dp(p.ocp);
  r.dense.setup_us = us_since(t0);
  r.prestabilised = dp.prestabilised;
  r.condition = dp.condition;
  r.pre_condition = dp.pre_condition;
  r.held_bytes = dp.held_bytes();
  r.nz = static_cast<long>(dp.dense.nz());
  r.rows = static_cast<long>(dp.dense.n_ineq());
  const double N = static_cast<double>(p.N);
  r.estimate_bytes = mpc::detail::condensed_qp_bytes(static_cast<double>(dp.dense.nz()),
                                                     N * static_cast<double>(p.n));
  t0 = Clock::now();
  qp::RiccatiIpm ipm(p.ocp);  // warm start on (QpSettings default)
  r.sparse.setup_us = us_since(t0);
  std::vector<double> times(static_cast<std::size_t>(reps));
  Vector x = p.x_init;
  steps = std::min(steps, p.steps);
  for (int k = 0; k < steps; ++k) {
    if (p.kicks.count(k)) x += p.kicks.at(k);
    p.set_sample(x, k);
    dp.load(p.ocp);
    // Dense: every repetition from the same hot start (the previous step's working set).
    Status st = Status::NotSetUp;
    for (int i = 0; i < reps; ++i) {
      const qp::DenseActiveSetSolver saved = *dp.solver;
      const auto a = Clock::now();
      st = dp.solve(p.ocp);
      times[static_cast<std::size_t>(i)] = us_since(a);
      if (i + 1 < reps) *dp.solver = saved;
    }
    r.dense.step_us.push_back(median(times));
    r.dense.max_it = std::max(r.dense.max_it, dp.solver->info().iterations);
    if (st != Status::Optimal) ++r.dense.failures;
    // Sparse: the same warm start (the previous step's solution) for every repetition.
    Status ss = Status::NotSetUp;
    for (int i = 0; i < reps; ++i) {
      const qp::RiccatiIpm saved = ipm;
      const auto a = Clock::now();
      ss = ipm.solve(p.ocp);
      times[static_cast<std::size_t>(i)] = us_since(a);
      if (i + 1 < reps) ipm = saved;
    }
    r.sparse.step_us.push_back(median(times));
    r.sparse.max_it = std::max(r.sparse.max_it, ipm.info().iterations);
    if (ss != Status::Optimal) ++r.sparse.failures;
    for (Index j = 0; j < p.N; ++j) {
      const auto sj = static_cast<std::size_t>(j);
      r.max_du = std::max(r.max_du, (dp.u.segment(dp.condenser.input_offset(j), p.ocp.dims[sj].nu) -
                                     ipm.solution().u[sj])
                                        .lpNorm<Eigen::Infinity>());
    }
    x = p.A * x + p.B * dp.u.head(p.m);
  }
  return r;
}

}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"Condensed vs sparse (Riccati) QPs by horizon", "bench_qp_crossover"};
  int reps = 5, steps = 30;
  std::vector<long> horizons;
  trackmpc::bench::add_count(app, "repetitions", reps, "repetitions per step");
  trackmpc::bench::add_count(app, "steps", steps, "closed-loop steps");
  app.add_option("horizon", horizons, "horizons N (default 50 100 200 400 600)")
      ->check(CLI::Range(1L, static_cast<long>(INT_MAX)));
  CLI11_PARSE(app, argc, argv);
  if (horizons.empty()) horizons = {50, 100, 200, 400, 600};
  std::printf(
      "Condensed (hot-started dense active set) vs sparse (RiccatiIpm, warm), %d "
      "repetitions per step, %d steps\n",
      reps, steps);
  std::printf("%-16s %5s %6s %6s %5s %5s %6s %10s %10s %10s %10s %9s %9s %9s %9s %8s\n", "problem",
              "N", "nz", "rows", "cond", "", "pcond", "dense_med", "dense_wst", "ipm_med",
              "ipm_wst", "d_setup", "i_setup", "est_MB", "held_MB", "max|du|");
  const char* only = std::getenv("CROSSOVER_ONLY");
  for (const char* base : {"di_track_N100", "quad_hover_N100"}) {
    if (only && std::string(only) != base) continue;
    const std::string path = bench::closed_loop_problem_path(base);
    const nlohmann::json j = bench::read_problem_json(path);
    for (const long N : horizons) {
      nlohmann::json jn = j;
      jn["N"] = N;
      bench::ClosedLoopProblem p = bench::build_closed_loop_problem(jn, path);
      const Result r = run(p, reps, steps);
      std::printf(
          "%-16s %5ld %6ld %6ld %5.0e %5s %6.0e %10.1f %10.1f %10.1f %10.1f %9.0f %9.0f %9.1f "
          "%9.1f "
          "%8.1e%s\n",
          base, N, r.nz, r.rows, r.condition, r.prestabilised ? "pre" : "plain", r.pre_condition,
          r.dense.median(), r.dense.worst(), r.sparse.median(), r.sparse.worst(), r.dense.setup_us,
          r.sparse.setup_us, r.estimate_bytes / 1e6, r.held_bytes / 1e6, r.max_du,
          (r.dense.failures || r.sparse.failures) ? "  (failures)" : "");
      std::fflush(stdout);
    }
  }
  return 0;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_qp_crossover", bench_main, argc, argv);
}
