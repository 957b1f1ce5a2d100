// Demo "replanning": a multicopter chases a moving goal and then makes an emergency stop,
// replanning a motion primitive (Mueller, Hehn & D'Andrea 2015) every control period with the
// Replanner (theory.md F.0/F.1). Writes the executed path, the per-call candidate counts and
// the thrust / body-rate profiles against the limits.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <vector>

#include "demos.hpp"
#include "trackmpc/io/write.hpp"
#include "trackmpc/multicopter.hpp"

namespace {

using namespace trackmpc;
using namespace trackmpc::multicopter;

// The goal: a lemniscate-like loop at 1–2 m height, and its velocity.
void goal_state(double t, Vector3& p, Vector3& v) {
  const double w = 0.45;
  p = Vector3(2.5 * std::sin(w * t), 1.5 * std::sin(2 * w * t), 1.5 + 0.4 * std::sin(w * t));
  v = Vector3(2.5 * w * std::cos(w * t), 3.0 * w * std::cos(2 * w * t), 0.4 * w * std::cos(w * t));
}

// Extremes of the flown samples.
struct Extremes {
  double max_thrust = 0, min_thrust = 1e9, max_rate = 0, max_v = 0, min_floor = 1e9;
};

// One row of replans.csv.
void log_call(std::ostream& calls, double t, const ReplannerResult& result) {
  const bool ok = result.status == Status::Ok;
  calls << t << "," << to_string(result.status) << "," << result.candidates_generated << ","
        << result.candidates_tested << "," << result.candidates_feasible << ","
        << result.rejected_thrust_high + result.rejected_thrust_low << "," << result.rejected_rates
        << "," << result.rejected_indeterminable << "," << result.rejected_velocity << ","
        << result.rejected_position << "," << (ok ? result.primitive.duration() : 0.0) << ","
        << result.solve_time_us << "\n";
}

// The rows of trajectory.csv for the period the loop just flew.
void log_period(std::ostream& traj, const ReplanningLoop& loop, bool stopping, Extremes& e) {
  const Matrix& S = loop.samples();
  const Index row0 = (loop.steps_done() - 1) * loop.samples_per_period();
  for (Index k = row0; k < row0 + loop.samples_per_period(); ++k) {
    const double ts = S(k, 0), f = S(k, 13), w = S(k, 14);
    const double speed = S.block<1, 3>(k, 4).norm();
    Vector3 gps, gvs;
    goal_state(ts, gps, gvs);
    traj << ts;
    for (Index c = 1; c < 10; ++c) traj << "," << S(k, c);
    traj << "," << f << "," << w << "," << speed << "," << gps[0] << "," << gps[1] << "," << gps[2]
         << "," << (stopping ? 1 : 0) << "\n";
    e.max_thrust = std::max(e.max_thrust, f);
    e.min_thrust = std::min(e.min_thrust, f);
    e.max_rate = std::max(e.max_rate, w);
    e.max_v = std::max(e.max_v, speed);
    e.min_floor = std::min(e.min_floor, S(k, 3));
  }
}

int run_replanning(const std::filesystem::path& dir, std::ostream& out) {
  Vehicle vehicle;  // f in [5, 30] m/s², |ω_xy| <= 20 rad/s
  vehicle.omega_max = 10.0;
  vehicle.v_max = 5.0;
  Environment env;
  env.half_spaces.push_back(floor_plane(0.0));
  env.has_arena = true;
  env.arena = Box{Vector3(-4, -3, 0), Vector3(4, 3, 3)};
  env.obstacles.push_back(Box{Vector3(-0.4, -0.4, 0.0), Vector3(0.4, 0.4, 1.4)});  // a pillar
  ReplannerSettings settings;
  settings.min_duration = 0.4;
  settings.max_duration = 2.5;
  settings.num_durations = 15;
  settings.duration_weight = 20.0;
  settings.test_all = true;  // full statistics for the figure
  Replanner planner(vehicle, env, settings);

  const double dt = 0.01;  // 100 Hz replanning
  const double t_stop = 9.0, t_end = 12.0;
  const int substeps = 5;  // profile samples per control period
  ReplanningLoopSettings loop_settings;
  loop_settings.period = dt;
  loop_settings.duration = t_end;
  loop_settings.sample_time = dt / substeps;
  // The library's loop: plan every dt, fly the result (a fresh plan or the replanner's own
  // fallback: the last feasible primitive, then an emergency stop) for one period.
  ReplanningLoop loop(planner, Vector3(-1.0, 1.0, 1.2), Vector3::Zero(), Vector3::Zero(),
                      loop_settings);

  std::ostringstream traj, calls;  // written atomically with the summary
  traj << std::setprecision(9)
       << "t,x,y,z,vx,vy,vz,ax,ay,az,thrust,rate,speed,goal_x,goal_y,goal_z,stopping\n";
  calls << std::setprecision(9)
        << "t,status,generated,tested,feasible,rejected_thrust,rejected_rates,"
           "rejected_indeterminable,rejected_velocity,rejected_position,duration,solve_us\n";
  std::vector<double> solve_us;
  Extremes e;
  const auto goal_at = [&](double t) {
    Vector3 gp, gv;
    goal_state(t, gp, gv);
    return t >= t_stop ? Goal::stop() : Goal::moving_point(gp, gv);
  };
  for (double t = 0.0; loop.step(goal_at(t)) == Status::Working; t = loop.time()) {
    solve_us.push_back(loop.result().solve_time_us);
    log_call(calls, t, loop.result());
    log_period(traj, loop, t >= t_stop, e);
  }
  const Index n_calls = loop.calls(), n_ok = loop.fresh_plans(), n_fallback = n_calls - n_ok;
  const Vector3 v = loop.velocity();
  std::sort(solve_us.begin(), solve_us.end());
  const double median_us = solve_us[solve_us.size() / 2], worst_us = solve_us.back();
  nlohmann::json summary = {
      {"kind", "replanning"},
      {"control_period_s", dt},
      {"t_stop_s", t_stop},
      {"t_end_s", t_end},
      {"limits",
       {{"f_min", vehicle.f_min},
        {"f_max", vehicle.f_max},
        {"omega_max", vehicle.omega_max},
        {"v_max", vehicle.v_max}}},
      {"obstacles", {{{"lower", {-0.4, -0.4, 0.0}}, {"upper", {0.4, 0.4, 1.4}}}}},
      {"arena", {{"lower", {-4, -3, 0}}, {"upper", {4, 3, 3}}}},
      {"replans", n_calls},
      {"replans_ok", n_ok},
      {"fallbacks", n_fallback},
      {"fallback_last_feasible", loop.kept_last_feasible()},
      {"fallback_emergency_stop", loop.emergency_stops()},
      {"not_flyable", loop.not_flyable()},
      {"candidates_per_call", settings.num_durations},
      {"solve_us_median", median_us},
      {"solve_us_worst", worst_us},
      {"max_thrust", e.max_thrust},
      {"min_thrust", e.min_thrust},
      {"max_rate", e.max_rate},
      {"max_speed", e.max_v},
      {"min_height", e.min_floor},
      {"final_speed", v.norm()},
      {"files", {"trajectory.csv", "replans.csv"}}};
  io::write_text_atomic(dir / "trajectory.csv", traj.str());
  io::write_text_atomic(dir / "replans.csv", calls.str());
  io::write_text_atomic(dir / "summary.json", summary.dump(2) + "\n");
  out << "  " << n_calls << " replans at 100 Hz (" << settings.num_durations
      << " candidate durations each), " << n_ok << " found a feasible primitive, " << n_fallback
      << " fell back (" << loop.kept_last_feasible() << " kept the last feasible primitive, "
      << loop.emergency_stops() << " stopped)\n"
      << "  plan(): median " << median_us << " us, worst " << worst_us << " us\n"
      << "  thrust in [" << e.min_thrust << ", " << e.max_thrust << "] of [" << vehicle.f_min
      << ", " << vehicle.f_max << "] m/s^2, max body rate " << e.max_rate << " of "
      << vehicle.omega_max << " rad/s, max speed " << e.max_v << " of " << vehicle.v_max << " m/s\n"
      << "  emergency stop at t = " << t_stop << " s: final speed " << v.norm() << " m/s\n";
  const bool limits_ok =
      e.max_thrust <= vehicle.f_max * (1 + 1e-9) && e.min_thrust >= vehicle.f_min * (1 - 1e-9) &&
      e.max_rate <= vehicle.omega_max * (1 + 1e-6) && e.min_floor > 0.0 && loop.not_flyable() == 0;
  return limits_ok ? 0 : 1;
}

}  // namespace

TRACKMPC_REGISTER_DEMO("replanning",
                       "multicopter chasing a moving goal, then an emergency stop, replanning "
                       "motion primitives at 100 Hz",
                       60, run_replanning);
