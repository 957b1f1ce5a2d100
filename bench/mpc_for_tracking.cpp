// Closed-loop timing of MpcForTracking itself on ../shared/bench/qp/di_track*.json (the seed's
// double integrator, MPC for tracking with terminal equality x(N) = x_s, offset cost
// |C x_s − r|²_T, steady states in ss_scale·Z; see each file's "description").
//
// Each closed loop is run `reps` times from a reset controller (cold first solve, then hot
// starts). For every step the median over the repetitions is taken; we print the median over
// steps and the worst step (the slowest step's median), as in shared/bench/README.md. Timed:
// the whole control() call (target-free here: the data update, the condensed-QP vector update
// and the dense active-set solve), measured around the call with steady_clock.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "step_timing.hpp"
#include "trackmpc/mpc.hpp"

using namespace trackmpc;
using namespace trackmpc::mpc;

namespace {

Matrix matrix(const nlohmann::json& j) {
  const Index r = static_cast<Index>(j.size()), c = static_cast<Index>(j[0].size());
  Matrix M(r, c);
  for (Index i = 0; i < r; ++i) {
    for (Index k = 0; k < c; ++k)
      M(i, k) = j[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
  }
  return M;
}

Vector vector(const nlohmann::json& j) {
  Vector v(static_cast<Index>(j.size()));
  for (Index i = 0; i < v.size(); ++i) v(i) = j[static_cast<std::size_t>(i)];
  return v;
}

int run(const std::string& file, int reps) {
  std::ifstream in(file);
  if (!in) {
    std::fprintf(stderr, "cannot open %s\n", file.c_str());
    return 1;
  }
  const nlohmann::json d = nlohmann::json::parse(in);
  const Matrix A = matrix(d["A"]), B = matrix(d["B"]), C = matrix(d["C"]);
  const model::LinearModel mdl(A, B, C);
  const Constraints Z =
      Constraints::box(vector(d["xmin"]), vector(d["xmax"]), vector(d["umin"]), vector(d["umax"]));
  MpcForTrackingSettings s;
  s.horizon = d["N"];
  s.Q = matrix(d["Q"]);
  s.R = matrix(d["R"]);
  s.terminal = TerminalKind::Equality;
  s.offset = OffsetCost::OutputQuadratic;  // |C x_s − r|²_T
  s.Q_s = matrix(d["T"]);
  s.R_s = Matrix::Zero(mdl.m(), mdl.m());
  s.lambda = d["steady_state_bound_scale"];
  MpcForTracking mft(mdl, Z, s);
  const Vector x0 = vector(d["x0"]);
  const int steps = d["closed_loop_steps"];
  std::vector<Vector> ref;
  for (const auto& r : d["reference"]) ref.push_back(vector(r));

  std::vector<std::vector<double>> t(static_cast<std::size_t>(steps));
  int failures = 0, iterations = 0, max_iterations = 0;
  Vector x(mdl.n()), tmp(mdl.n());
  double final_err = 0.0;
  for (int rep = 0; rep < reps; ++rep) {
    mft.reset();
    x = x0;
    for (int k = 0; k < steps; ++k) {
      const auto t0 = bench::Clock::now();
      const MpcForTrackingResult& res = mft.control(x, ref[static_cast<std::size_t>(k)]);
      t[static_cast<std::size_t>(k)].push_back(bench::elapsed_us(t0, bench::Clock::now()));
      if (rep == 0) {
        failures += res.status != Status::Optimal;
        iterations += res.qp.iterations;
        max_iterations = std::max(max_iterations, res.qp.iterations);
      }
      tmp.noalias() = A * x;
      tmp.noalias() += B * res.u;
      x = tmp;
    }
    if (rep == 0) final_err = (C * x - ref.back()).cwiseAbs().maxCoeff();
  }
  const bench::StepStats st = bench::step_stats(t);
  std::printf(
      "%-14s N=%-3d QP %ld vars %ld rows | control(): median %.2f us, worst step %.2f us "
      "(k=%ld) | %d failures, %.1f mean / %d max iterations, final |y-r| %.1e\n",
      std::string(d["name"]).c_str(), static_cast<int>(s.horizon),
      static_cast<long>(mft.qp_variables()), static_cast<long>(mft.qp_constraints()), st.median,
      st.worst, static_cast<long>(st.worst_step), failures, static_cast<double>(iterations) / steps,
      max_iterations, final_err);
  return failures == 0 ? 0 : 1;
}

}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"The MPC for tracking's control() on the shared problems", "bench_mpc_for_tracking"};
  int reps = 300;
  std::string shared = TRACKMPC_SHARED_DIR;
  trackmpc::bench::add_count(app, "repetitions", reps, "closed-loop repetitions");
  app.add_option("shared-dir", shared, "the shared folder if not at ../shared of the source tree")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const std::string dir = shared + "/bench/qp/";
  int rc = 0;
  rc |= run(dir + "di_track.json", reps);
  rc |= run(dir + "di_track_N10.json", reps);
  std::printf(
      "goal (DAQP 0.9.1, shared/bench/README.md): di_track 0.38 / 2.1 us, "
      "di_track_N10 0.83 / 9.7 us\n");
  return rc;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_mpc_for_tracking", bench_main, argc, argv);
}
