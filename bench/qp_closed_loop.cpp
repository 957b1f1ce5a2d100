// Closed-loop MPC QP benchmark (shared/bench/README.md, section 1): each problem file is built
// as an OcpQp (bench/qp_problems.hpp), condensed, and solved at every closed-loop step with the
// plant equal to the model. Only solve() is timed (and, pre-stabilised, the recovery of u from v).
// Each of `reps` repetitions runs the whole closed loop from a cold start; per step we take the
// median over repetitions, then report the median of those (median) and their maximum (worst step),
// as the README defines.
//
// Usage: bench_qp_closed_loop [repetitions=20] [problem ...]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "qp_problems.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/riccati_ipm.hpp"

namespace {

using namespace trackmpc;
using Clock = std::chrono::steady_clock;

struct Peer {
  const char* name;
  double median, worst;
};

// README section 1: DAQP 0.9.1, hot-started, the best peer in every column (long horizons:
// the README's "Long horizons" paragraph).
Peer daqp(const std::string& problem) {
  if (problem == "di_track") return {"DAQP", 0.38, 2.1};
  if (problem == "di_track_N10") return {"DAQP", 0.83, 9.7};
  if (problem == "quad_hover") return {"DAQP", 1.34, 3.0};
  if (problem == "quad_hover_N30") return {"DAQP", 8.6, 17.8};
  if (problem == "random_mpc") return {"DAQP", 24.8, 247.0};
  if (problem == "di_track_N100") return {"DAQP", 25.8, 157.0};
  if (problem == "quad_hover_N100") return {"DAQP", 101.0, 249.0};
  return {"-", 0, 0};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

struct Row {
  std::string problem, solver;
  double median_us = 0, worst_us = 0, setup_us = 0, update_us = -1, accuracy = 0;
  double mean_it = 0;
  int max_it = 0, failures = 0, reference_failures = 0, worst_step = 0;
  long nz = 0, rows = 0;
};

// The largest |u_k − u_ref,k| over the horizon: z (inputs in the layout of `c`) against an OcpQp
// solution.
double input_error(const qp::Condenser& c, const Vector& z, const qp::OcpQpSolution& ref) {
  double e = 0.0;
  for (std::size_t k = 0; k + 1 < ref.u.size(); ++k) {
    const Index nu = ref.u[k].size();
    e = std::max(e, (z.segment(c.input_offset(static_cast<Index>(k)), nu) - ref.u[k])
                        .lpNorm<Eigen::Infinity>());
  }
  return e;
}

// One closed loop of the hot-started dense active set on the plain or the pre-stabilised
// condensed QP (qp::Prestabiliser). Accuracy: against the Riccati interior point on the OcpQp
// itself at tolerances 1e-12 (cold), whose KKT system does not depend on the condensing.
Row run_active_set(bench::ClosedLoopProblem p, int reps, bool prestabilised) {
  Row row;
  row.problem = p.name;
  row.solver = prestabilised ? "DenseActiveSet (pre)" : "DenseActiveSet (hot)";
  qp::DenseQp dense;
  qp::OcpQp ocp_v;
  qp::Prestabiliser pre;
  const auto t0 = Clock::now();
  qp::Condenser condenser;
  if (prestabilised) {
    pre = qp::Prestabiliser(p.ocp, ocp_v);
    condenser = qp::Condenser(ocp_v, dense);
  } else {
    condenser = qp::Condenser(p.ocp, dense);
  }
  qp::DenseActiveSetSolver solver(dense);
  row.nz = static_cast<long>(dense.nz());
  row.rows = static_cast<long>(dense.n_ineq());
  row.setup_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  if (!prestabilised) {
    // The update path for new model data or weights (here the same data): the condensed
    // matrices and the solver's factorisations recomputed in place, median of 5.
    std::vector<double> t;
    for (int i = 0; i < 5; ++i) {
      const auto a = Clock::now();
      condenser.update_matrices(p.ocp, dense);
      solver.update_matrices(dense);
      t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - a).count());
    }
    row.update_us = median(t);
  }
  qp::QpSettings tight;
  tight.tol_primal = 1e-12;
  tight.tol_dual = 1e-12;
  tight.tol_complementarity = 1e-13;
  tight.warm_start = false;
  tight.max_iterations = 500;
  qp::RiccatiIpm reference(p.ocp, tight);
  Vector u(dense.nz());

  const int steps = p.steps;
  std::vector<std::vector<double>> times(static_cast<std::size_t>(steps));
  long total_it = 0;
  for (int rep = 0; rep < reps; ++rep) {
    solver.reset_warm_start();
    Vector x = p.x_init;
    for (int k = 0; k < steps; ++k) {
      if (p.kicks.count(k)) x += p.kicks.at(k);
      p.set_sample(x, k);
      if (prestabilised) pre.update(p.ocp, ocp_v);
      condenser.update(prestabilised ? ocp_v : p.ocp, dense);
      const auto a = Clock::now();
      const Status st = solver.solve(dense);
      if (prestabilised) {
        pre.recover(p.ocp, condenser, solver.solution().z, u);
      } else {
        u = solver.solution().z;
      }
      const auto b = Clock::now();
      times[static_cast<std::size_t>(k)].push_back(
          std::chrono::duration<double, std::micro>(b - a).count());
      if (rep == 0) {
        if (st != Status::Optimal) ++row.failures;
        total_it += solver.info().iterations;
        row.max_it = std::max(row.max_it, solver.info().iterations);
        if (reference.solve(p.ocp) == Status::Optimal) {
          row.accuracy = std::max(row.accuracy, input_error(condenser, u, reference.solution()));
        } else {
          ++row.reference_failures;
          std::fprintf(stderr, "%s step %d: reference %s (primal %.1e, dual %.1e)\n",
                       p.name.c_str(), k, to_string(reference.info().status),
                       reference.info().primal_residual, reference.info().dual_residual);
        }
      }
      x = p.A * x + p.B * u.head(p.m);
    }
  }
  std::vector<double> step_medians;
  for (int k = 0; k < steps; ++k) {
    const double m = median(times[static_cast<std::size_t>(k)]);
    step_medians.push_back(m);
    if (m > row.worst_us) {
      row.worst_us = m;
      row.worst_step = k;
    }
  }
  row.median_us = median(step_medians);
  row.mean_it = static_cast<double>(total_it) / steps;
  return row;
}

}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"Closed-loop MPC QPs of the shared problems", "bench_qp_closed_loop"};
  std::vector<std::string> args;
  app.add_option("args", args,
                 "repetitions (a count from 1 to INT_MAX, default 20) and problem names, in any "
                 "order (default: all problems)");
  CLI11_PARSE(app, argc, argv);
  int reps = 20;
  std::vector<std::string> names;
  for (const std::string& a : args) {
    if (!a.empty() && a.find_first_not_of("0123456789") == std::string::npos) {
      if (!CLI::detail::lexical_cast(a, reps) || reps < 1) {
        std::fprintf(stderr, "repetitions: expected an integer from 1 to %d, got '%s'\n", INT_MAX,
                     a.c_str());
        return 2;
      }
    } else {
      names.push_back(a);
    }
  }
  if (names.empty()) names = bench::closed_loop_problem_names();
  std::printf("Closed-loop MPC QPs (shared/bench/qp), %d repetitions, times of solve() only\n",
              reps);
  std::printf("%-15s %-22s %6s %5s %9s %9s %5s %9s %9s %8s %10s %10s %10s\n", "problem", "solver",
              "nz", "rows", "median_us", "worst_us", "@step", "mean_it", "max_it", "fails",
              "accuracy", "setup_us", "update_us");
  for (const auto& name : names) {
    bench::ClosedLoopProblem p =
        bench::load_closed_loop_problem(bench::closed_loop_problem_path(name));
    for (const bool pre : {false, true}) {
      const Row r = run_active_set(p, reps, pre);
      char update[32] = "-";
      if (r.update_us >= 0) std::snprintf(update, sizeof update, "%.0f", r.update_us);
      std::printf("%-15s %-22s %6ld %5ld %9.2f %9.2f %5d %9.2f %9d %8d %10.1e %10.0f %10s%s\n",
                  r.problem.c_str(), r.solver.c_str(), r.nz, r.rows, r.median_us, r.worst_us,
                  r.worst_step, r.mean_it, r.max_it, r.failures, r.accuracy, r.setup_us, update,
                  r.reference_failures ? "  (reference failed at some steps)" : "");
    }
    const Peer peer = daqp(name);
    std::printf("%-15s %-22s %6s %5s %9.2f %9.2f   (shared README figures, another day)\n", "",
                "peer: DAQP 0.9.1", "", "", peer.median, peer.worst);
  }
  return 0;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_qp_closed_loop", bench_main, argc, argv);
}
