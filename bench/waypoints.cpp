// Minimum-jerk / minimum-snap waypoint trajectories on bench/traj/waypoints_K{10,100,1000}.csv
// (bench/README.md section 2): rest at both ends, interior waypoints fix position only,
// durations from the file. Prints median / p99 / worst per-call times of
//   solve()              the real-time call on a WaypointSolver sized once for K (build the banded
//                        system, factorise, solve: what MINCO's setParameters does), and
//   construct + solve    allocating a new solver every time,
// beside MINCO's published figures, and the energies beside the README's.
// Usage: bench_waypoints [path/to/shared] [repetitions]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "trackmpc/multicopter.hpp"

using namespace trackmpc;
using namespace trackmpc::multicopter;

namespace {

struct Data {
  Eigen::Matrix3Xd q;
  Vector T;
};

bool read(const std::string& path, Data& d) {
  std::ifstream in(path);
  if (!in.good()) return false;
  std::vector<double> w, T;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string tag, f;
    std::getline(ss, tag, ',');
    std::vector<double> v;
    while (std::getline(ss, f, ',')) v.push_back(std::stod(f));
    if (tag == "w") w.insert(w.end(), v.begin() + 1, v.end());
    if (tag == "T") T.push_back(v[1]);
  }
  d.q = Eigen::Map<Eigen::Matrix3Xd>(w.data(), 3, static_cast<Index>(w.size() / 3));
  d.T = Eigen::Map<Vector>(T.data(), static_cast<Index>(T.size()));
  return true;
}

std::string shared_dir() {
  if (std::ifstream(std::string(TRACKMPC_SHARED_DIR) + "/bench/README.md").good()) {
    return TRACKMPC_SHARED_DIR;
  }
  // From a worktree /work/wt/<name>: the shared folder sits two levels above the checkout
  // (TRACKMPC_SHARED_DIR is "<checkout>/../shared").
  const std::string shared = TRACKMPC_SHARED_DIR;
  const std::string repo = shared.substr(0, shared.rfind("/../shared"));
  return repo + "/../../shared";
}

struct Stats {
  double median, p99, worst;
};

Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {v[v.size() / 2], v[std::min(v.size() - 1, v.size() * 99 / 100)], v.back()};
}

double now_us() {
  return std::chrono::duration<double, std::micro>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"MINCO banded solves through K waypoints", "bench_waypoints"};
  std::string shared;
  int reps_arg = 0;
  app.add_option("shared-dir", shared, "the shared folder (default: found)");
  app.add_option("repetitions", reps_arg, "repetitions (default: 20000, 2000 at K = 1000)")
      ->check(CLI::Range(1, INT_MAX));
  CLI11_PARSE(app, argc, argv);
  const std::string dir = shared.empty() ? shared_dir() : shared;
  const int Ks[] = {10, 100, 1000};
  const double readme_energy[2][3] = {{1575.7295888, 17531.3545004, 226749.167571},
                                      {27137.8934523, 172507.18454, 2335985.88704}};
  const double minco_us[2][3] = {{2.4, 26, 266}, {4.3, 50, 508}};
  std::printf("bench_waypoints: MINCO banded solve through K waypoints (times in us)\n");
  std::printf("%-4s %5s | %9s %9s %9s | %12s %9s | %8s | %16s %16s %8s\n", "s", "K", "solve med",
              "p99", "worst", "constr+solve", "worst", "MINCO", "energy", "README", "rel.err");
  for (int si = 0; si < 2; ++si) {
    const int s = si == 0 ? 3 : 4;
    for (int ki = 0; ki < 3; ++ki) {
      Data d;
      const std::string path = dir + "/bench/traj/waypoints_K" + std::to_string(Ks[ki]) + ".csv";
      if (!read(path, d)) {
        std::fprintf(stderr, "cannot read %s\n", path.c_str());
        return 1;
      }
      const int M = static_cast<int>(d.T.size());
      const int reps = reps_arg > 0 ? reps_arg : (Ks[ki] == 1000 ? 2000 : 20000);
      WaypointSolver solver(s, M);
      std::vector<double> t_solve, t_full;
      t_solve.reserve(reps);
      t_full.reserve(reps / 4 + 1);
      double sink = 0.0;
      for (int r = 0; r < 50; ++r) solver.solve(d.q, d.T);  // warm up
      for (int r = 0; r < reps; ++r) {
        const double t0 = now_us();
        solver.solve(d.q, d.T);
        t_solve.push_back(now_us() - t0);
        sink += solver.trajectory().coefficients()(0, 0);
      }
      for (int r = 0; r < reps / 4 + 1; ++r) {
        const double t0 = now_us();
        WaypointSolver fresh(s, M);
        fresh.solve(d.q, d.T);
        t_full.push_back(now_us() - t0);
        sink += fresh.trajectory().coefficients()(0, 0);
      }
      const Stats a = stats(t_solve), b = stats(t_full);
      const double E = solver.energy();
      const double ref = readme_energy[si][ki];
      std::printf("%-4d %5d | %9.2f %9.2f %9.2f | %12.2f %9.2f | %8.1f | %16.7f %16.7f %8.1e\n", s,
                  Ks[ki], a.median, a.p99, a.worst, b.median, b.worst, minco_us[si][ki], E, ref,
                  std::abs(E - ref) / ref);
      if (sink == 12345.678) std::printf(" ");
    }
  }
  std::printf("MINCO = ZJU-FAST-Lab GCOPTER minco.hpp, construct + solve (bench/README.md).\n");
  return 0;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_waypoints", bench_main, argc, argv);
}
