// Closed-loop benchmark of RiccatiIpm on the five MPC QPs of /work/shared/bench/qp (README
// section 1; problems built by bench/qp_problems.hpp exactly as each file describes).
// Per closed-loop step the same QP is solved `reps` times (cold start each time, as an IPM
// runs); the step's time is the median over the repetitions. Printed: median over steps and
// worst step (µs), iterations, and accuracy = max over steps of ‖u − u_ref‖∞ against the
// condensed dual active-set solver run to its default 1e-9 tolerances. Only solve() is timed.
//   usage: bench_qp_ipm [reps=15] [problem ...]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "qp_problems.hpp"
#include "trackmpc/core/timer.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/riccati_ipm.hpp"

using namespace trackmpc;
using namespace trackmpc::qp;

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"RiccatiIpm in closed loop, cold start per solve", "bench_qp_ipm"};
  int reps = 15;
  std::vector<std::string> names;
  trackmpc::bench::add_count(app, "repetitions", reps, "repetitions per step");
  app.add_option("problem", names, "shared problems (default: all)");
  CLI11_PARSE(app, argc, argv);
  if (names.empty()) names = bench::closed_loop_problem_names();
  std::printf("RiccatiIpm, closed loop, cold start per solve, %d repetitions per step\n", reps);
  std::printf("%-16s %8s %10s %10s %6s %10s %10s %s\n", "problem", "setup_us", "median_us",
              "worst_us", "iters", "max|du|", "maxKKT", "failures");
  for (const std::string& name : names) {
    bench::ClosedLoopProblem p =
        bench::load_closed_loop_problem(bench::closed_loop_problem_path(name));
    Stopwatch setup_clock;
    QpSettings s;
    s.warm_start = false;
    RiccatiIpm ipm(p.ocp, s);
    const double setup_us = setup_clock.elapsed_us();
    DenseQp dense;
    Condenser condenser(p.ocp, dense);
    DenseActiveSetSolver das(dense);
    OcpQpSolution ref;
    ref.resize(p.ocp);
    std::vector<double> step_us, times(static_cast<std::size_t>(reps));
    Vector x = p.x_init;
    double max_du = 0.0, max_kkt = 0.0;
    int failures = 0, iters_max = 0;
    Vector xn(p.n);
    for (int k = 0; k < p.steps; ++k) {
      if (p.kicks.count(k)) x += p.kicks.at(k);
      p.set_sample(x, k);
      Status st = Status::NotSetUp;
      for (int r = 0; r < reps; ++r) {
        Stopwatch clock;
        st = ipm.solve(p.ocp);
        times[static_cast<std::size_t>(r)] = clock.elapsed_us();
      }
      step_us.push_back(median(times));
      iters_max = std::max(iters_max, ipm.info().iterations);
      if (st != Status::Optimal) ++failures;
      max_kkt = std::max({max_kkt, ipm.info().primal_residual, ipm.info().dual_residual});
      condenser.update(p.ocp, dense);
      if (das.solve(dense) == Status::Optimal) {
        condenser.expand(p.ocp, das.solution(), ref);
        for (std::size_t j = 0; j < ref.u.size(); ++j) {
          if (ref.u[j].size()) {
            max_du = std::max(max_du, (ipm.solution().u[j] - ref.u[j]).lpNorm<Eigen::Infinity>());
          }
        }
      }
      xn.noalias() = p.A * x;
      xn.noalias() += p.B * ipm.solution().u[0].head(p.m);
      x = xn;
    }
    std::printf("%-16s %8.1f %10.1f %10.1f %6d %10.1e %10.1e %d\n", name.c_str(), setup_us,
                median(step_us), *std::max_element(step_us.begin(), step_us.end()), iters_max,
                max_du, max_kkt, failures);
  }
  return 0;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_qp_ipm", bench_main, argc, argv);
}
