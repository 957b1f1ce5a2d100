// Time-optimal jerk-limited rest-to-rest motion on ../shared/bench/traj/ruckig_R1_first1000.csv
// (bench/README.md section 2: positions U[−5,5]³ at rest, per-axis limits v 5, a 10, j 50; the
// last column is ruckig's optimal duration). Times one 3-axis plan() (all axes synchronised) per
// instance: the median over repetitions of each instance, then the median and the worst of those
// over the 1000 instances; also a plan() followed by 100 evaluations along the motion. Checks the
// durations against the file's.
// Second workload, the general case (jerk_limited_state.hpp): bench/data/jerk_states_seed1_1000.csv
// (bench/gen_jerk_states.py: random 3-DoF start and target positions, velocities and
// accelerations within the same limits, v_min = −5). Times one StateTrajectory::plan() (step 1 on
// three axes, the synchronised duration, step 2 on the others) and step 1 alone, the same way;
// optionally writes the durations (one per line) for a comparison with another implementation.
// Third workload, starts outside the limits (the brake pre-trajectory):
// bench/data/jerk_states_brake_seed1_1000.csv (gen_jerk_states.py --outside), timed the same way.
// Usage: bench_jerk_limited [path/to/shared] [repetitions] [durations-out.csv]
//                           [brake-durations-out.csv]
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bench_args.hpp"
#include "trackmpc/multicopter/jerk_limited.hpp"
#include "trackmpc/multicopter/jerk_limited_state.hpp"

using namespace trackmpc;
using namespace trackmpc::multicopter;

namespace {

struct Instance {
  Vector3 p0, p1;
  double duration;
};

// The rows of a CSV file of numbers after its header line, each row's fields as doubles.
std::vector<std::vector<double>> csv_rows(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<double>> rows;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f;
    std::vector<double> v;
    while (std::getline(ss, f, ',')) v.push_back(std::stod(f));
    rows.push_back(std::move(v));
  }
  return rows;
}

std::vector<Instance> read(const std::string& path) {
  std::vector<Instance> out;
  for (const auto& v : csv_rows(path)) {
    if (v.size() == 20)
      out.push_back({Vector3(v[1], v[2], v[3]), Vector3(v[10], v[11], v[12]), v[19]});
  }
  return out;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct StateInstance {
  std::array<KinematicState, 3> start, target;
};

std::vector<StateInstance> read_states(const std::string& path) {
  std::vector<StateInstance> out;
  for (const auto& v : csv_rows(path)) {
    if (v.size() != 19) continue;
    StateInstance inst;
    for (std::size_t k = 0; k < 3; ++k) {
      inst.start[k] = {v[1 + k], v[4 + k], v[7 + k]};
      inst.target[k] = {v[10 + k], v[13 + k], v[16 + k]};
    }
    out.push_back(inst);
  }
  return out;
}

// Times plan() of the full-state workload; returns false if an instance is not planned.
bool full_state_workload(const std::string& path, const char* label, int reps,
                         const char* durations_out) {
  const auto instances = read_states(path);
  if (instances.empty()) {
    std::fprintf(stderr, "bench_jerk_limited: cannot read %s\n", path.c_str());
    return false;
  }
  const StateLimits limits{5.0, -5.0, 10.0, 50.0};
  StateTrajectory traj;
  std::array<StateAxis, 3> axes;
  using clock = std::chrono::steady_clock;
  std::vector<double> per_plan, per_step1, samples(static_cast<std::size_t>(reps)), durations;
  volatile double sink = 0.0;
  int failed = 0, skipped = 0, braked = 0;
  for (const auto& inst : instances) {
    for (int r = 0; r < reps; ++r) {
      const auto t0 = clock::now();
      traj.plan(inst.start, inst.target, limits);
      const auto t1 = clock::now();
      samples[static_cast<std::size_t>(r)] =
          std::chrono::duration<double, std::nano>(t1 - t0).count();
      sink = sink + traj.duration();
    }
    per_plan.push_back(median(samples));
    failed += !traj.valid();
    skipped += traj.skipped_blocked_interval();
    for (int k = 0; k < 3; ++k) braked += traj.axis(k).brake_duration() > 0.0;
    durations.push_back(traj.duration());
    for (int r = 0; r < reps; ++r) {
      const auto t0 = clock::now();
      for (std::size_t k = 0; k < 3; ++k) axes[k].plan(inst.start[k], inst.target[k], limits);
      const auto t1 = clock::now();
      samples[static_cast<std::size_t>(r)] =
          std::chrono::duration<double, std::nano>(t1 - t0).count();
      sink = sink + axes[0].duration();
    }
    per_step1.push_back(median(samples));
  }
  std::printf("jerk-limited %s, 3 axes, %zu instances of %s, %d repetitions each\n", label,
              instances.size(), path.c_str(), reps);
  std::printf("  plan()                 median %8.1f ns   worst %8.1f ns\n", median(per_plan),
              *std::max_element(per_plan.begin(), per_plan.end()));
  std::printf("  step 1 (3 axes)        median %8.1f ns   worst %8.1f ns\n", median(per_step1),
              *std::max_element(per_step1.begin(), per_step1.end()));
  std::printf(
      "  durations median %.3f s, max %.3f s; %d synchronised past a blocked interval; "
      "%d axes braked; %d not planned\n",
      median(durations), *std::max_element(durations.begin(), durations.end()), skipped, braked,
      failed);
  if (durations_out != nullptr) {
    std::FILE* f = std::fopen(durations_out, "w");
    if (f == nullptr) {
      std::fprintf(stderr, "bench_jerk_limited: cannot write %s\n", durations_out);
      return false;
    }
    for (double d : durations) std::fprintf(f, "%.17g\n", d);
    std::fclose(f);
  }
  return failed == 0;
}

}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"Time-optimal jerk-limited motion against ruckig's durations", "bench_jerk_limited"};
  std::string shared = TRACKMPC_SHARED_DIR;
  int reps = 2001;
  std::string full_out, brake_out;
  app.add_option("shared-dir", shared, "the shared folder")->capture_default_str();
  trackmpc::bench::add_count(app, "repetitions", reps, "repetitions per instance");
  app.add_option("full-state-out", full_out, "write the full-state durations here");
  app.add_option("brake-out", brake_out, "write the brake workload's durations here");
  CLI11_PARSE(app, argc, argv);
  const auto instances = read(shared + "/bench/traj/ruckig_R1_first1000.csv");
  if (instances.empty()) {
    std::fprintf(stderr, "bench_jerk_limited: cannot read %s/bench/traj/ruckig_R1_first1000.csv\n",
                 shared.c_str());
    return 1;
  }
  const JerkLimits limits{5.0, 10.0, 50.0};
  JerkLimitedTrajectory traj;
  using clock = std::chrono::steady_clock;
  std::vector<double> per_plan, per_plan_eval, samples(static_cast<std::size_t>(reps));
  double max_rel = 0.0;
  volatile double sink = 0.0;
  Vector3 p, v, a, j;
  for (const auto& inst : instances) {
    for (int r = 0; r < reps; ++r) {
      const auto t0 = clock::now();
      traj.plan(inst.p0, inst.p1, limits);
      const auto t1 = clock::now();
      samples[static_cast<std::size_t>(r)] =
          std::chrono::duration<double, std::nano>(t1 - t0).count();
      sink = sink + traj.duration();
    }
    per_plan.push_back(median(samples));
    max_rel = std::max(max_rel, std::abs(traj.duration() - inst.duration) / inst.duration);
    for (int r = 0; r < std::min(reps, 201); ++r) {
      const auto t0 = clock::now();
      traj.plan(inst.p0, inst.p1, limits);
      for (int k = 0; k < 100; ++k) {
        traj.evaluate(traj.duration() * k / 99.0, p, v, a, j);
        sink = sink + p(0);
      }
      const auto t1 = clock::now();
      samples[static_cast<std::size_t>(r)] =
          std::chrono::duration<double, std::nano>(t1 - t0).count();
    }
    per_plan_eval.push_back(
        median(std::vector<double>(samples.begin(), samples.begin() + std::min(reps, 201))));
  }
  std::printf("jerk-limited rest-to-rest, 3 axes, %zu instances, %d repetitions each\n",
              instances.size(), reps);
  std::printf(
      "  plan()                 median %8.1f ns   worst %8.1f ns   (ruckig README, another machine "
      "and day: 1330 ns median)\n",
      median(per_plan), *std::max_element(per_plan.begin(), per_plan.end()));
  std::printf("  plan() + 100 evaluate  median %8.1f ns   worst %8.1f ns\n", median(per_plan_eval),
              *std::max_element(per_plan_eval.begin(), per_plan_eval.end()));
  std::printf("  durations vs ruckig: max relative difference %.2e\n", max_rel);
  const std::string data = std::string(TRACKMPC_SOURCE_DIR) + "/bench/data/";
  const bool full_ok =
      full_state_workload(data + "jerk_states_seed1_1000.csv", "full state", std::min(reps, 201),
                          full_out.empty() ? nullptr : full_out.c_str());
  const bool brake_ok =
      full_state_workload(data + "jerk_states_brake_seed1_1000.csv", "start outside the limits",
                          std::min(reps, 201), brake_out.empty() ? nullptr : brake_out.c_str());
  return max_rel < 1e-9 && full_ok && brake_ok ? 0 : 1;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_jerk_limited", bench_main, argc, argv);
}
