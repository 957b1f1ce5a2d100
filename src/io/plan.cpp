// Running a plan file: io::PlanSpec -> a multicopter trajectory (primitive, waypoints or a
// replanning run) -> trajectory.csv + summary.json. Reading it is src/io/plan_file.cpp.
#include "trackmpc/io/plan.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "io/json_util.hpp"
#include "io/yaml_reader.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/timer.hpp"
#include "trackmpc/io/write.hpp"
#include "trackmpc/multicopter/feasibility.hpp"
#include "trackmpc/multicopter/flat_trajectory.hpp"
#include "trackmpc/multicopter/motion_primitive.hpp"
#include "trackmpc/multicopter/replanning_loop.hpp"
#include "trackmpc/multicopter/time_allocation.hpp"
#include "trackmpc/multicopter/waypoints.hpp"

namespace trackmpc::io {

using nlohmann::json;
namespace mc = multicopter;

namespace {

// One output row: t, p, v, a, j, thrust f = ‖a − g‖, roll/pitch rate ‖j − (z·j)z‖/f
// (Mellinger & Kumar 2011; theory.md F.2).
void sample_row(Matrix& S, Index k, double t, const Vector3& p, const Vector3& v, const Vector3& a,
                const Vector3& j, const Vector3& g) {
  const Vector3 thrust = a - g;
  const double f = thrust.norm();
  double rate = std::numeric_limits<double>::infinity();
  if (f > 0) {
    const Vector3 z = thrust / f;
    rate = (j - z.dot(j) * z).norm() / f;
  }
  mc::set_sample_row(S, k, t, p, v, a, j, f, rate);
}

// Limits checked on the samples: thrust, rates, speed, environment.
json sampled_limits(const Matrix& S, const mc::Vehicle& veh, const mc::Environment& env, bool& ok) {
  json j;
  const double f_lo = S.col(13).minCoeff(), f_hi = S.col(13).maxCoeff();
  const double w_hi = S.col(14).maxCoeff();
  double v_hi = 0.0;
  bool env_ok = true;
  for (Index k = 0; k < S.rows(); ++k) {
    const Vector3 p = S.block<1, 3>(k, 1).transpose();
    v_hi = std::max(v_hi, S.block<1, 3>(k, 4).norm());
    for (const auto& h : env.half_spaces) env_ok = env_ok && h.normal.dot(p - h.point) > 0;
    if (env.has_arena) env_ok = env_ok && env.arena.contains(p);
    for (const auto& b : env.obstacles) env_ok = env_ok && !b.contains(p);
  }
  j["thrust_min"] = f_lo;
  j["thrust_max"] = f_hi;
  j["rate_max"] = w_hi;
  j["speed_max"] = v_hi;
  j["environment_ok"] = env_ok;
  ok = f_lo >= veh.f_min && f_hi <= veh.f_max && w_hi <= veh.omega_max &&
       (veh.v_max <= 0 || v_hi <= veh.v_max) && env_ok;
  return j;
}

json vehicle_json(const mc::Vehicle& v) {
  return {{"mass", v.mass},           {"f_min", v.f_min}, {"f_max", v.f_max},
          {"omega_max", v.omega_max}, {"v_max", v.v_max}, {"gravity", detail::vec_json(v.gravity)}};
}

Index sample_count(double T, double dt) {
  return static_cast<Index>(std::floor(T / dt + 1e-9)) + 1;
}

}  // namespace

namespace {

// One primitive, tested by the conservative input test, the speed limit and the environment.
void run_primitive(const PlanSpec& p, PlanResult& out, json& s, std::ostream& line) {
  mc::EndState end;
  end.position = p.end.position;
  end.velocity = p.end.velocity;
  end.acceleration = p.end.acceleration;
  const std::uint8_t mask = (p.end.has_position ? mc::fix::position : 0) |
                            (p.end.has_velocity ? mc::fix::velocity : 0) |
                            (p.end.has_acceleration ? mc::fix::acceleration : 0);
  end.fixed = {mask, mask, mask};
  mc::MotionPrimitive prim;
  Stopwatch watch;
  const Status st =
      prim.generate(p.start.position, p.start.velocity, p.start.acceleration, end, p.duration);
  const double us = watch.elapsed_us();
  if (!is_success(st))
    throw InvalidArgument("primitive", std::string("generation failed: ") + to_string(st));
  const mc::FeasibilityChecker checker(p.vehicle, p.min_section);
  const mc::InputFeasibility input = checker.check_input(prim);
  const bool speed_ok = checker.check_velocity(prim);
  const mc::CollisionVerdict col = mc::check_collision(prim, p.environment);
  const Vector3 g = p.vehicle.gravity;
  const Index n = sample_count(p.duration, p.sample_time);
  out.samples.resize(n, 15);
  for (Index k = 0; k < n; ++k) {
    const double t = std::min(p.duration, static_cast<double>(k) * p.sample_time);
    sample_row(out.samples, k, t, prim.position(t), prim.velocity(t), prim.acceleration(t),
               prim.jerk(t), g);
  }
  bool sampled_ok = false;
  s["sampled"] = sampled_limits(out.samples, p.vehicle, p.environment, sampled_ok);
  out.feasible =
      input == mc::InputFeasibility::Feasible && speed_ok && col == mc::CollisionVerdict::Free;
  s["cost"] = prim.cost();
  s["duration"] = p.duration;
  s["generation_time_us"] = us;
  s["input_feasibility"] = mc::to_string(input);
  s["speed_ok"] = speed_ok;
  s["collision"] = mc::to_string(col);
  s["alpha"] = detail::vec_json(prim.alpha());
  s["beta"] = detail::vec_json(prim.beta());
  s["gamma"] = detail::vec_json(prim.gamma());
  line << "primitive: J = " << prim.cost() << " m^2/s^6, input test: " << mc::to_string(input)
       << ", speed " << (speed_ok ? "ok" : "too high") << ", collision: " << mc::to_string(col);
}

// The error of a waypoint trajectory that is not finite (overflow), at waypoints.points, naming
// the waypoint of largest magnitude (the one that overflows).
[[noreturn]] void non_finite_waypoints(const PlanSpec& p, const std::string& why) {
  Index worst = 0;
  p.points.cwiseAbs().rowwise().maxCoeff().maxCoeff(&worst);
  std::ostringstream os;
  os << "waypoint " << worst << " = [" << p.points(worst, 0) << ", " << p.points(worst, 1) << ", "
     << p.points(worst, 2) << "]: the trajectory through it is not finite (" << why
     << "); expected waypoints whose distances, divided by the durations, stay far below 1e100";
  const auto it = p.locations.find("waypoints.points");
  const SourceLocation loc = it != p.locations.end() ? it->second : SourceLocation{0, 0};
  throw SetUpError(p.file, loc.line, loc.column, "waypoints.points", os.str());
}

// A minimum-jerk/snap trajectory through waypoints, thrust and rates checked on the samples.
// A solution or a sample that is not finite is an error (SetUpError at waypoints.points),
// never a written result.
// A set-up failure of the waypoint planning, at the file key it concerns.
[[noreturn]] void waypoints_failed(const PlanSpec& p, const std::string& key,
                                   const std::string& what) {
  const auto it = p.locations.find(key);
  const SourceLocation loc = it != p.locations.end() ? it->second : SourceLocation{0, 0};
  throw SetUpError(p.file, loc.line, loc.column, key, what);
}

// waypoints.time_allocation: the durations minimising energy + ρ·time, from p.durations.
mc::PiecewisePolynomial allocate_times(const PlanSpec& p, json& s) {
  const int M = static_cast<int>(p.points.rows()) - 1;
  mc::TimeAllocationSettings settings;
  settings.time_weight = *p.time_weight;
  mc::TimeAllocator allocator(p.order, M, settings);
  const mc::TimeAllocator::Points q = p.points.transpose();
  const mc::TimeAllocationResult r = allocator.optimize(q, p.durations);
  if (!is_success(r.status)) {
    waypoints_failed(p, "waypoints.time_allocation",
                     std::string("the time allocation failed: ") + to_string(r.status));
  }
  s["allocation"] = {{"status", to_string(r.status)},
                     {"time_weight", settings.time_weight},
                     {"iterations", r.iterations},
                     {"evaluations", r.evaluations},
                     {"initial_durations", detail::vec_json(p.durations)},
                     {"durations", detail::vec_json(allocator.durations())},
                     {"initial_objective", r.initial_objective},
                     {"objective", r.objective},
                     {"energy", r.energy},
                     {"total_time", r.total_time},
                     {"solve_time_us", r.solve_time_us}};
  return allocator.trajectory();
}

// waypoints.scale_to_limits: yaw along the path, then the smallest feasible time scaling.
mc::PiecewisePolynomial scale_times(const PlanSpec& p, const mc::PiecewisePolynomial& position,
                                    json& s) {
  mc::FlatTrajectory trajectory(position, mc::heading_yaw(position, p.order));
  mc::TimeScalingSettings settings;
  settings.samples_per_segment = 100;
  const mc::LimitReport before = mc::check_limits(trajectory, p.vehicle, 100);
  const mc::TimeScalingResult r = mc::scale_to_limits(trajectory, p.vehicle, settings);
  if (r.status != Status::Ok) {
    waypoints_failed(p, "waypoints.scale_to_limits",
                     std::string("no time scaling keeps the limits: ") + to_string(r.status));
  }
  s["scaling"] = {{"factor", r.factor},
                  {"feasible_before", before.feasible},
                  {"max_thrust_before", before.max_thrust},
                  {"max_tilt_rate_before", before.max_tilt_rate},
                  {"feasible", r.report.feasible},
                  {"min_thrust", r.report.min_thrust},
                  {"max_thrust", r.report.max_thrust},
                  {"max_tilt_rate", r.report.max_tilt_rate},
                  {"total_time", trajectory.total_duration()}};
  return trajectory.position();
}

void run_waypoints(const PlanSpec& p, PlanResult& out, json& s, std::ostream& line) {
  Stopwatch watch;
  mc::PiecewisePolynomial traj;
  try {
    traj = p.time_weight ? allocate_times(p, s)
                         : mc::minimum_derivative_trajectory(p.points, p.durations, p.order);
  } catch (const NumericalError& e) {
    non_finite_waypoints(p, e.what());
  }
  if (p.scale_to_limits) traj = scale_times(p, traj, s);
  const double us = watch.elapsed_us();
  const double T = traj.total_duration();
  const Vector3 g = p.vehicle.gravity;
  const Index n = sample_count(T, p.sample_time);
  out.samples.resize(n, 15);
  for (Index k = 0; k < n; ++k) {
    const double t = std::min(T, static_cast<double>(k) * p.sample_time);
    sample_row(out.samples, k, t, traj.evaluate(t, 0), traj.evaluate(t, 1), traj.evaluate(t, 2),
               traj.evaluate(t, 3), g);
  }
  if (!out.samples.allFinite()) non_finite_waypoints(p, "thrust or body rate overflow");
  s["sampled"] = sampled_limits(out.samples, p.vehicle, p.environment, out.feasible);
  s["order"] = p.order;
  s["energy"] = traj.energy(p.order);
  s["duration"] = T;
  s["generation_time_us"] = us;
  s["points"] = detail::mat_json(p.points);
  Vector durations(traj.num_segments());
  for (Index i = 0; i < durations.size(); ++i) durations(i) = traj.duration(static_cast<int>(i));
  s["durations"] = detail::vec_json(durations);
  line << "waypoints: " << p.points.rows() << " points, order " << p.order;
  if (s.contains("allocation")) {
    line << ", time allocation (rho = " << *p.time_weight << ") "
         << s["allocation"]["status"].get<std::string>();
  }
  if (s.contains("scaling")) line << ", scaled by k = " << s["scaling"]["factor"].get<double>();
  line << ", T = " << T << " s, limits on samples: " << (out.feasible ? "held" : "VIOLATED");
}

// A replanning run through the library's one loop (multicopter::ReplanningLoop): a primitive
// replanned every period from the state reached and flown for one period, the replanner's own
// fallback when no candidate is feasible.
void run_replanning(const PlanSpec& p, PlanResult& out, json& s, std::ostream& line) {
  mc::Replanner planner(p.vehicle, p.environment, p.replanner);
  mc::ReplanningLoopSettings ls;
  ls.period = p.period;
  ls.duration = p.duration;
  ls.sample_time = p.sample_time;
  mc::ReplanningLoop loop(planner, p.start.position, p.start.velocity, p.start.acceleration, ls);
  std::vector<double> times;
  times.reserve(static_cast<std::size_t>(loop.calls()));
  Index failed = 0;
  long generated = 0, tested = 0;
  json call_log = json::array();
  mc::Goal goal = p.goal;
  const mc::Goal stop = mc::Goal::stop();
  const auto goal_at = [&](double t) -> const mc::Goal& {
    if (p.stop_at && t >= *p.stop_at) return stop;
    if (p.lissajous) {
      const PlanSpec::Lissajous& l = *p.lissajous;
      const Eigen::Array3d angle = l.rate.array() * t + l.phase.array();
      goal.position = l.centre.array() + l.amplitude.array() * angle.sin();
      goal.velocity = l.amplitude.array() * l.rate.array() * angle.cos();
    } else if (goal.kind == mc::Goal::Kind::Point && goal.moving) {
      goal.position = p.goal.position + goal.velocity * t;
    }
    return goal;
  };
  for (double t0 = 0.0; loop.step(goal_at(t0)) == Status::Working; t0 = loop.time()) {
    const mc::ReplannerResult& res = loop.result();
    times.push_back(res.solve_time_us);
    generated += res.candidates_generated;
    tested += res.candidates_tested;
    if (res.status != Status::Ok) ++failed;
    call_log.push_back({{"t", t0},
                        {"status", to_string(res.status)},
                        {"fallback", mc::to_string(res.fallback)},
                        {"cost", res.cost},
                        {"feasible", res.candidates_feasible},
                        {"tested", res.candidates_tested}});
  }
  out.samples = loop.samples();
  bool sampled_ok = false;
  s["sampled"] = sampled_limits(out.samples, p.vehicle, p.environment, sampled_ok);
  std::sort(times.begin(), times.end());
  const Index calls = loop.calls();
  const Vector3& pos = loop.position();
  const double speed = loop.velocity().norm();
  s["calls"] = calls;
  s["failed_calls"] = failed;
  s["fallback"] = mc::to_string(p.replanner.fallback);
  s["fallback_last_feasible"] = loop.kept_last_feasible();
  s["fallback_emergency_stop"] = loop.emergency_stops();
  s["not_flyable_calls"] = loop.not_flyable();
  s["candidates_generated_mean"] = static_cast<double>(generated) / static_cast<double>(calls);
  s["candidates_tested_mean"] = static_cast<double>(tested) / static_cast<double>(calls);
  s["solve_time_median_us"] = times[times.size() / 2];
  s["solve_time_max_us"] = times.back();
  s["final_position"] = detail::vec_json(pos);
  s["final_speed"] = speed;
  if (goal.kind != mc::Goal::Kind::Stop && !p.stop_at) {
    // Against the goal of the last call, as before the loop moved into the library.
    const double t_last = static_cast<double>(calls - 1) * p.period;
    s["final_goal_distance"] = (pos - goal_at(t_last).position).norm();
  }
  s["call_log"] = call_log;
  out.feasible = failed == 0;
  line << "replanning: " << calls << " calls, " << failed << " without a feasible candidate ("
       << loop.kept_last_feasible() << " kept the last feasible primitive, "
       << loop.emergency_stops() << " stopped), median " << times[times.size() / 2]
       << " us, final speed " << speed << " m/s";
}

}  // namespace

PlanResult run_plan(const PlanSpec& p) {
  p.vehicle.validate();
  p.environment.validate();
  PlanResult out;
  json s;
  s["kind"] = "plan";
  s["name"] = p.name;
  s["plan_kind"] = to_string(p.kind);
  s["vehicle"] = vehicle_json(p.vehicle);
  s["trajectory"] = "trajectory.csv";
  s["columns"] = {"t",  "px", "py", "pz", "vx", "vy",     "vz",  "ax",
                  "ay", "az", "jx", "jy", "jz", "thrust", "rate"};
  std::ostringstream line;
  switch (p.kind) {
    case PlanSpec::Kind::Primitive: run_primitive(p, out, s, line); break;
    case PlanSpec::Kind::Waypoints: run_waypoints(p, out, s, line); break;
    case PlanSpec::Kind::Replanning: run_replanning(p, out, s, line); break;
  }
  s["feasible"] = out.feasible;
  out.summary_json = s.dump(2);
  out.lines.push_back(line.str());
  return out;
}

void write_plan(const std::filesystem::path& dir, const PlanSpec& plan, const PlanResult& r) {
  (void)plan;
  std::string csv = "t,px,py,pz,vx,vy,vz,ax,ay,az,jx,jy,jz,thrust,rate\n";
  char buf[64];
  for (Index k = 0; k < r.samples.rows(); ++k) {
    for (Index c = 0; c < r.samples.cols(); ++c) {
      const int n = std::snprintf(buf, sizeof(buf), "%s%.17g", c ? "," : "", r.samples(k, c));
      csv.append(buf, static_cast<std::size_t>(n));
    }
    csv += '\n';
  }
  write_directory_atomic(dir, [&](const std::filesystem::path& tmp) {
    write_text_atomic(tmp / "trajectory.csv", csv);
    write_text_atomic(tmp / "summary.json", r.summary_json + "\n");
  });
}

}  // namespace trackmpc::io
