// Motion-primitive benchmark of /work/shared/bench/README.md section 2: replays the workload
// exactly (std::mt19937_64(1), u = (x >> 11)·2⁻⁵³, value = lo + (hi − lo)·u, draws in the
// listed order), checks the first instances against the published dump, then times
// generate / + input test / + input + floor test for modes A, B, C over 1e6 instances and
// prints the median ns per instance over repetitions next to the reference implementation's
// figures. Also times Replanner::plan for a few goal kinds.
//
//   bench_primitives [instances=1000000] [repetitions=5]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <time.h>

#include "bench_args.hpp"
#include "trackmpc/multicopter.hpp"

using namespace trackmpc;
using namespace trackmpc::multicopter;

namespace {

struct Instance {
  Vector3 p0, v0, a0, pf, vf, af;
  double T;
};

class Workload {
 public:
  explicit Workload(std::uint64_t seed) : rng_(seed) {}
  double uniform(double lo, double hi) {
    const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
    return lo + (hi - lo) * u;
  }
  Instance next() {
    Instance in;
    // One statement per draw: the order of evaluation of function arguments is unspecified.
    in.p0[0] = uniform(-2, 2);
    in.p0[1] = uniform(-2, 2);
    in.p0[2] = uniform(1, 3);
    for (int k = 0; k < 3; ++k) in.v0[k] = uniform(-2, 2);
    for (int k = 0; k < 3; ++k) in.a0[k] = uniform(-2, 2);
    in.pf[0] = uniform(-2, 2);
    in.pf[1] = uniform(-2, 2);
    in.pf[2] = uniform(1, 3);
    for (int k = 0; k < 3; ++k) in.vf[k] = uniform(-2, 2);
    for (int k = 0; k < 3; ++k) in.af[k] = uniform(-2, 2);
    in.T = uniform(1, 3);
    return in;
  }

 private:
  std::mt19937_64 rng_;
};

// Compares the first instances with the published dump; returns the number checked (or -1).
int check_dump(const std::string& path, double& max_diff) {
  std::ifstream f(path);
  if (!f) return -1;
  std::string line;
  std::getline(f, line);  // header
  Workload w(1);
  int n = 0;
  max_diff = 0;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    if (v.size() != 20) continue;
    const Instance in = w.next();
    const double mine[19] = {in.p0[0], in.p0[1], in.p0[2], in.v0[0], in.v0[1], in.v0[2], in.a0[0],
                             in.a0[1], in.a0[2], in.pf[0], in.pf[1], in.pf[2], in.vf[0], in.vf[1],
                             in.vf[2], in.af[0], in.af[1], in.af[2], in.T};
    for (int i = 0; i < 19; ++i) max_diff = std::max(max_diff, std::abs(mine[i] - v[i + 1]));
    ++n;
  }
  return n;
}

using Clock = std::chrono::steady_clock;

// CPU time of this thread, ns: on a shared, loaded machine it excludes the time the thread
// was preempted (wall time is reported too).
double thread_cpu_ns() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e9 * double(ts.tv_sec) + double(ts.tv_nsec);
}

struct ModeResult {
  double ns[3];           // median wall ns per instance: generate, +input, +input+floor
  double cpu_ns[3];       // median thread-CPU ns per instance
  double worst_ns[3];     // slowest repetition
  double input_feasible;  // fraction
  double both_feasible;   // fraction input feasible and above the floor
  long verdicts[5] = {0, 0, 0, 0, 0};
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

ModeResult run_mode(std::uint8_t mask, long n_instances, int reps) {
  Vehicle vehicle;
  vehicle.f_min = 5;
  vehicle.f_max = 30;
  vehicle.omega_max = 20;
  vehicle.gravity = Vector3(0, 0, -9.81);
  const FeasibilityChecker checker(vehicle, 0.02);
  const HalfSpace floor = floor_plane(0.0);
  const long chunk = 4096;
  std::vector<Instance> buf(chunk);
  std::vector<EndState> ends(chunk);
  ModeResult r{};
  std::vector<double> times[3], cpu_times[3];
  volatile double sink = 0;
  for (int rep = 0; rep < reps; ++rep) {
    for (int level = 0; level < 3; ++level) {
      Workload w(1);
      double total_ns = 0, total_cpu = 0;
      long n_input = 0, n_both = 0;
      double acc = 0;
      for (long done = 0; done < n_instances; done += chunk) {
        const long m = std::min(chunk, n_instances - done);
        for (long i = 0; i < m; ++i) {
          buf[i] = w.next();
          ends[i] = EndState::with_mask(buf[i].pf, buf[i].vf, buf[i].af, mask);
        }
        MotionPrimitive p;
        const double c0 = thread_cpu_ns();
        const auto t0 = Clock::now();
        if (level == 0) {
          for (long i = 0; i < m; ++i) {
            p.generate(buf[i].p0, buf[i].v0, buf[i].a0, ends[i], buf[i].T);
            acc += p.cost();
          }
        } else if (level == 1) {
          for (long i = 0; i < m; ++i) {
            p.generate(buf[i].p0, buf[i].v0, buf[i].a0, ends[i], buf[i].T);
            n_input += checker.check_input(p) == InputFeasibility::Feasible;
          }
        } else {
          for (long i = 0; i < m; ++i) {
            p.generate(buf[i].p0, buf[i].v0, buf[i].a0, ends[i], buf[i].T);
            const bool in_ok = checker.check_input(p) == InputFeasibility::Feasible;
            const bool floor_ok = stays_in_half_space(p, floor);
            n_both += in_ok && floor_ok;
          }
        }
        total_ns += std::chrono::duration<double, std::nano>(Clock::now() - t0).count();
        total_cpu += thread_cpu_ns() - c0;
      }
      sink = sink + acc;
      times[level].push_back(total_ns / n_instances);
      cpu_times[level].push_back(total_cpu / n_instances);
      if (rep == 0 && level == 1) r.input_feasible = double(n_input) / n_instances;
      if (rep == 0 && level == 2) r.both_feasible = double(n_both) / n_instances;
    }
  }
  // Verdict histogram (untimed).
  Workload w(1);
  MotionPrimitive p;
  for (long i = 0; i < n_instances; ++i) {
    const Instance in = w.next();
    p.generate(in.p0, in.v0, in.a0, EndState::with_mask(in.pf, in.vf, in.af, mask), in.T);
    ++r.verdicts[static_cast<int>(checker.check_input(p))];
  }
  for (int l = 0; l < 3; ++l) {
    r.ns[l] = median(times[l]);
    r.cpu_ns[l] = median(cpu_times[l]);
    r.worst_ns[l] = *std::max_element(times[l].begin(), times[l].end());
  }
  return r;
}

void bench_replanner(int reps) {
  Vehicle vehicle;
  Environment env;
  env.half_spaces.push_back(floor_plane(0.0));
  env.obstacles.push_back(Box{Vector3(0.5, -0.5, 0.0), Vector3(1.5, 0.5, 2.5)});
  struct Case {
    const char* name;
    Goal goal;
    bool test_all;
  };
  const Case cases[] = {
      {"point goal, 11 durations, first feasible", Goal::point(Vector3(2.5, 1.5, 1.2)), false},
      {"point goal, 11 durations, test all", Goal::point(Vector3(2.5, 1.5, 1.2)), true},
      {"stop, 11 durations, test all", Goal::stop(), true},
      {"region 3x3x3, 297 candidates, test all",
       Goal::region_at_rest(Box{Vector3(2, 1, 0.5), Vector3(3, 2, 1.5)}), true},
  };
  std::printf("\nReplanner::plan (from random states near (-1.5, 0, 1), floor + 1 box obstacle)\n");
  std::printf("  %-44s %10s %10s %10s %8s %8s\n", "case", "median us", "worst us", "cpu us",
              "tested", "feasible");
  for (const auto& c : cases) {
    ReplannerSettings s;
    s.test_all = c.test_all;
    s.duration_weight = 1.0;
    Replanner planner(vehicle, env, s);
    ReplannerResult r;
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    std::vector<double> us, cpu_us;
    long tested = 0, feasible = 0;
    const int calls = 2000 * reps;
    for (int i = 0; i < calls; ++i) {
      const Vector3 p0 = Vector3(-1.5, 0, 1) + Vector3(u(rng), u(rng), u(rng));
      const Vector3 v0 = 2 * Vector3(u(rng), u(rng), u(rng));
      const double c0 = thread_cpu_ns();
      const auto t0 = Clock::now();
      // t advances one 50 ms period a call: an infeasible call continues the kept plan.
      planner.plan(p0, v0, Vector3::Zero(), c.goal, 0.05 * i, r);
      us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
      cpu_us.push_back(1e-3 * (thread_cpu_ns() - c0));
      tested += r.candidates_tested;
      feasible += r.candidates_feasible;
    }
    std::printf("  %-44s %10.2f %10.2f %10.2f %8.1f %8.1f\n", c.name, median(us),
                *std::max_element(us.begin(), us.end()), median(cpu_us), double(tested) / calls,
                double(feasible) / calls);
  }
}

}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"Motion primitives and their feasibility tests", "bench_primitives"};
  long n = 1000000;
  int reps = 5;
  trackmpc::bench::add_count(app, "instances", n, "random instances");
  trackmpc::bench::add_count(app, "repetitions", reps, "repetitions");
  CLI11_PARSE(app, argc, argv);
  double diff = 0;
  // The shared benchmark data: $TRACKMPC_SHARED_DIR if set, else the path given at build time.
  const char* env_dir = std::getenv("TRACKMPC_SHARED_DIR");
  const std::string shared = env_dir ? env_dir : TRACKMPC_SHARED_DIR;
  const int checked = check_dump(shared + "/bench/traj/rapid_instances_seed1_first1000.csv", diff);
  if (checked < 0) {
    std::printf(
        "workload: %s/bench/traj/rapid_instances_seed1_first1000.csv not found (set "
        "TRACKMPC_SHARED_DIR), not checked\n",
        shared.c_str());
  } else {
    std::printf("workload: first %d instances match the dump (max |difference| = %.3g)\n", checked,
                diff);
    if (diff > 1e-15) {
      std::printf("workload: MISMATCH with the published dump\n");
      return 1;
    }
  }
  std::printf(
      "motion primitives: %ld instances, %d repetitions; ns per instance: median wall (worst wall) "
      "/ median thread CPU [reference]\n",
      n, reps);
  struct Ref {
    const char* mode;
    std::uint8_t mask;
    double ns[3];
    double both;
  };
  const Ref refs[] = {{"A (p,v,a)", fix::all, {67, 335, 1084}, 93.73},
                      {"B (p,v)", fix::position | fix::velocity, {48, 258, 987}, 96.64},
                      {"C (p)", fix::position, {37, 199, 740}, 97.42}};
  std::printf("  %-10s %-24s %-24s %-24s %-22s %s\n", "mode", "generate", "+ input",
              "+ input + floor", "both feasible", "verdicts F/TH/TL/R/I");
  for (const auto& ref : refs) {
    const ModeResult r = run_mode(ref.mask, n, reps);
    char cols[3][64];
    for (int l = 0; l < 3; ++l) {
      std::snprintf(cols[l], sizeof cols[l], "%.0f (%.0f) / %.0f [%.0f]", r.ns[l], r.worst_ns[l],
                    r.cpu_ns[l], ref.ns[l]);
    }
    std::printf("  %-10s %-24s %-24s %-24s %6.2f%% [%.2f%%]        %ld/%ld/%ld/%ld/%ld\n", ref.mode,
                cols[0], cols[1], cols[2], 100 * r.both_feasible, ref.both, r.verdicts[0],
                r.verdicts[1], r.verdicts[2], r.verdicts[3], r.verdicts[4]);
  }
  bench_replanner(std::max(1, reps / 2));
  return 0;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_primitives", bench_main, argc, argv);
}
