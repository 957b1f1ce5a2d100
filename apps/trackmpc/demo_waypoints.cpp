// Demo "waypoints": a 3-D minimum-snap trajectory through 8 waypoints, with time allocation
// (energy + ρ·time, MINCO gradients, L-BFGS), yaw along the direction of travel and time
// scaling to a vehicle's thrust and body-rate limits (theory.md F.2–F.4). Writes
//   path.csv       t, position, velocity, yaw, thrust, body rates, tilt rate (100 Hz)
//   waypoints.csv  index, position, knot time
//   summary.json   kind "waypoints", limits, allocation and scaling numbers
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "demos.hpp"
#include "trackmpc/io/write.hpp"
#include "trackmpc/multicopter.hpp"

namespace {

using namespace trackmpc;
using namespace trackmpc::multicopter;

constexpr int kOrder = 4;  // minimum snap

Vehicle demo_vehicle() {
  Vehicle vehicle;
  vehicle.mass = 1.2;
  vehicle.f_min = 4.0;
  vehicle.f_max = 16.0;
  vehicle.omega_max = 3.0;
  vehicle.validate();
  return vehicle;
}

// A loop around a courtyard, climbing and descending (m).
Eigen::Matrix3Xd courtyard_waypoints() {
  Eigen::Matrix3Xd q(3, 8);
  q << 0.0, 3.0, 6.0, 7.0, 5.0, 1.5, -1.0, 0.0,    //
      0.0, 1.0, 0.0, -3.0, -5.5, -5.0, -2.5, 0.0,  //
      1.0, 1.5, 2.5, 3.0, 2.5, 2.0, 1.5, 1.0;
  return q;
}

// Extremes of the sampled thrust and tilt rate.
struct Profile {
  double max_tilt = 0.0, max_f = 0.0, min_f = 1e300;
};

// Everything summary.json and the console report are made of.
struct WaypointsOutcome {
  const Vehicle& vehicle;
  const Eigen::Matrix3Xd& q;
  const TimeAllocationSettings& alloc_settings;
  const TimeAllocationResult& alloc;
  const Vector& T0;
  const Vector& T_alloc;
  const LimitReport& before;
  const TimeScalingResult& scaling;
  const FlatTrajectory& trajectory;
  const CollisionResult& floor;
  Profile profile;
};

// path.csv at 100 Hz; returns the profile's extremes.
Profile write_path_csv(const std::filesystem::path& dir, const FlatTrajectory& trajectory,
                       const Vehicle& vehicle) {
  const auto samples = trajectory.sample(100.0, vehicle);
  std::ostringstream path;
  path << std::setprecision(10) << "t,x,y,z,vx,vy,vz,speed,yaw,thrust,p,q,r,tilt_rate,status\n";
  Profile pr;
  for (std::size_t k = 0; k < samples.states.size(); ++k) {
    const auto& o = samples.outputs[k];
    const auto& st = samples.states[k];
    const double tilt = std::hypot(st.body_rates(0), st.body_rates(1));
    pr.max_tilt = std::max(pr.max_tilt, tilt);
    pr.max_f = std::max(pr.max_f, st.thrust);
    pr.min_f = std::min(pr.min_f, st.thrust);
    path << samples.time(static_cast<Index>(k)) << "," << o.position.x() << "," << o.position.y()
         << "," << o.position.z() << "," << o.velocity.x() << "," << o.velocity.y() << ","
         << o.velocity.z() << "," << o.velocity.norm() << "," << o.yaw << "," << st.thrust << ","
         << st.body_rates(0) << "," << st.body_rates(1) << "," << st.body_rates(2) << "," << tilt
         << "," << to_string(st.status) << "\n";
  }
  io::write_text_atomic(dir / "path.csv", path.str());
  return pr;
}

void write_waypoints_csv(const std::filesystem::path& dir, const Eigen::Matrix3Xd& q,
                         const FlatTrajectory& trajectory) {
  const int M = static_cast<int>(q.cols()) - 1;
  std::ostringstream wp;
  wp << std::setprecision(10) << "i,x,y,z,t\n";
  for (int j = 0; j <= M; ++j) {
    wp << j << "," << q(0, j) << "," << q(1, j) << "," << q(2, j) << ","
       << trajectory.position().start_time(j) << "\n";
  }
  io::write_text_atomic(dir / "waypoints.csv", wp.str());
}

void write_summary(const std::filesystem::path& dir, const WaypointsOutcome& r) {
  auto vec = [](const Vector& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  nlohmann::json j;
  j["kind"] = "waypoints";
  j["order"] = kOrder;
  j["vehicle"] = {{"mass", r.vehicle.mass},
                  {"f_min", r.vehicle.f_min},
                  {"f_max", r.vehicle.f_max},
                  {"omega_max", r.vehicle.omega_max}};
  j["allocation"] = {{"status", to_string(r.alloc.status)},
                     {"time_weight", r.alloc_settings.time_weight},
                     {"iterations", r.alloc.iterations},
                     {"evaluations", r.alloc.evaluations},
                     {"initial_durations", vec(r.T0)},
                     {"durations", vec(r.T_alloc)},
                     {"initial_objective", r.alloc.initial_objective},
                     {"objective", r.alloc.objective},
                     {"energy", r.alloc.energy},
                     {"total_time", r.alloc.total_time},
                     {"solve_time_us", r.alloc.solve_time_us}};
  j["scaling"] = {{"factor", r.scaling.factor},
                  {"feasible_before", r.before.feasible},
                  {"max_thrust_before", r.before.max_thrust},
                  {"max_tilt_rate_before", r.before.max_tilt_rate},
                  {"feasible", r.scaling.report.feasible},
                  {"total_time", r.trajectory.total_duration()}};
  j["profile"] = {{"min_thrust", r.profile.min_f},
                  {"max_thrust", r.profile.max_f},
                  {"max_tilt_rate", r.profile.max_tilt}};
  j["floor_check"] = {{"height", 0.5}, {"certified_free", r.floor.free}};
  j["files"] = {"path.csv", "waypoints.csv"};
  io::write_text_atomic(dir / "summary.json", j.dump(2));
}

void print_report(std::ostream& out, const WaypointsOutcome& r) {
  const int M = static_cast<int>(r.q.cols()) - 1;
  const Profile& pr = r.profile;
  out << std::setprecision(4) << "  " << M + 1
      << " waypoints, minimum snap, rho = " << r.alloc_settings.time_weight << ": allocation "
      << to_string(r.alloc.status) << " in " << r.alloc.iterations << " iterations ("
      << std::setprecision(3) << r.alloc.solve_time_us << " us), K " << r.alloc.initial_objective
      << " -> " << r.alloc.objective << "\n";
  out << "  allocated total time " << r.alloc.total_time << " s; limits before scaling: max thrust "
      << r.before.max_thrust << " m/s^2, max tilt rate " << r.before.max_tilt_rate << " rad/s\n";
  out << "  time scaling k = " << r.scaling.factor << " -> " << r.trajectory.total_duration()
      << " s; thrust in [" << pr.min_f << ", " << pr.max_f << "] of [" << r.vehicle.f_min << ", "
      << r.vehicle.f_max << "], tilt rate <= " << pr.max_tilt << " of " << r.vehicle.omega_max
      << " rad/s\n";
  out << "  floor z >= 0.5 m: " << (r.floor.free ? "certified free" : "NOT certified") << "\n";
}

int run_waypoints(const std::filesystem::path& dir, std::ostream& out) {
  const Vehicle vehicle = demo_vehicle();
  const Eigen::Matrix3Xd q = courtyard_waypoints();
  const int M = static_cast<int>(q.cols()) - 1;
  const int s = kOrder;
  // Initial guess: 1 m/s along each chord.
  Vector T0(M);
  for (int i = 0; i < M; ++i) T0(i) = std::max(0.5, (q.col(i + 1) - q.col(i)).norm());

  TimeAllocationSettings alloc_settings;
  alloc_settings.time_weight = 200.0;
  TimeAllocator allocator(s, M, alloc_settings);
  const TimeAllocationResult alloc = allocator.optimize(q, T0);
  if (!is_success(alloc.status)) {
    out << "time allocation failed: " << to_string(alloc.status) << "\n";
    return 1;
  }
  const Vector T_alloc = allocator.durations();

  const PiecewisePolynomial& position = allocator.trajectory();
  FlatTrajectory trajectory(position, heading_yaw(position, s));
  const LimitReport before = check_limits(trajectory, vehicle, 100);
  TimeScalingSettings scaling_settings;
  scaling_settings.samples_per_segment = 100;
  const TimeScalingResult scaling = scale_to_limits(trajectory, vehicle, scaling_settings);
  if (scaling.status != Status::Ok) {
    out << "time scaling failed: " << to_string(scaling.status) << "\n";
    return 1;
  }
  // A certified check against the floor (z ≥ 0.5 m) of the final position trajectory.
  const CollisionResult floor = check_half_space(trajectory.position(), Vector3(0, 0, -1), -0.5);

  const Profile profile = write_path_csv(dir, trajectory, vehicle);
  write_waypoints_csv(dir, q, trajectory);
  const WaypointsOutcome outcome{vehicle, q,       alloc_settings, alloc, T0,     T_alloc,
                                 before,  scaling, trajectory,     floor, profile};
  write_summary(dir, outcome);
  print_report(out, outcome);
  return scaling.report.feasible && floor.free ? 0 : 1;
}

}  // namespace

TRACKMPC_REGISTER_DEMO("waypoints",
                       "minimum-snap trajectory through 8 waypoints, time allocation and scaling "
                       "to thrust/body-rate limits",
                       60, run_waypoints);
