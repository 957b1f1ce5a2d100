// Plan files: YAML -> io::PlanSpec (located errors), is_plan_file and describe. Running a plan
// (the trajectory, its samples and summary.json) is src/io/plan.cpp.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "io/yaml_reader.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io/plan.hpp"
#include "trackmpc/multicopter/replanner.hpp"

namespace trackmpc::io {
namespace {

using detail::YamlReader;
namespace mc = multicopter;

std::string read_file(const std::filesystem::path& path) {
  return detail::read_input_file(path);
}

template <typename F>
void checked(const YamlReader& in, const YAML::Node& node, const std::string& path, F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    in.fail(node, path, e.what());
  }
}

// Positions, velocities and accelerations are squared in the trajectories' costs: entries
// beyond 1e100 overflow there and come back as a failed generation without a key.
Vector3 vec3(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  const Vector3 v = in.vector(node, path, 3);
  if (v.cwiseAbs().maxCoeff() > 1e100) {
    in.fail(node, path, "expected entries of magnitude <= 1e100 (they are squared in the cost)");
  }
  return v;
}

double positive(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  const double v = in.number(node, path);
  if (!(v > 0)) in.fail(node, path, "expected a positive number");
  return v;
}

FlatStateSpec parse_state(const YamlReader& in, const YAML::Node& node, const std::string& path,
                          bool partial) {
  FlatStateSpec s;
  if (!node.IsDefined()) return s;
  in.expect_map(node, path, {"position", "velocity", "acceleration"});
  auto one = [&](const char* key, Vector3& out, bool& has) {
    has = node[key].IsDefined() || !partial;
    if (node[key].IsDefined()) out = vec3(in, node[key], YamlReader::join(path, key));
  };
  one("position", s.position, s.has_position);
  one("velocity", s.velocity, s.has_velocity);
  one("acceleration", s.acceleration, s.has_acceleration);
  if (partial && !s.has_position && !s.has_velocity && !s.has_acceleration) {
    in.fail(node, path, "expected at least one of position, velocity, acceleration");
  }
  return s;
}

mc::Box parse_box3(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  in.expect_map(node, path, {"lower", "upper"});
  mc::Box b;
  b.lower = vec3(in, in.required(node, path, "lower"), YamlReader::join(path, "lower"));
  b.upper = vec3(in, in.required(node, path, "upper"), YamlReader::join(path, "upper"));
  checked(in, node, path, [&] { b.validate(path.c_str()); });
  return b;
}

mc::Vehicle parse_vehicle(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  mc::Vehicle v;
  if (!node.IsDefined()) return v;
  in.expect_map(node, path, {"mass", "f_min", "f_max", "omega_max", "v_max", "gravity"});
  auto num = [&](const char* key, double& out) {
    if (node[key].IsDefined()) out = in.number(node[key], YamlReader::join(path, key));
  };
  num("mass", v.mass);
  num("f_min", v.f_min);
  num("f_max", v.f_max);
  num("omega_max", v.omega_max);
  num("v_max", v.v_max);
  if (node["gravity"].IsDefined()) v.gravity = vec3(in, node["gravity"], path + ".gravity");
  try {
    v.validate();
  } catch (const InvalidArgument& e) {
    // "Vehicle.f_max" -> the key vehicle.f_max, at its own line when the file gives it.
    const std::string arg = e.argument();
    const std::string key = arg.rfind("Vehicle.", 0) == 0 ? arg.substr(8) : "";
    const std::string what = std::string(e.what()).substr(arg.size() + 2);
    if (!key.empty() && node[key].IsDefined()) {
      in.fail(node[key], YamlReader::join(path, key.c_str()), what);
    }
    in.fail(node, key.empty() ? path : YamlReader::join(path, key.c_str()), what);
  }
  return v;
}

mc::Environment parse_environment(const YamlReader& in, const YAML::Node& node,
                                  const std::string& path) {
  mc::Environment e;
  if (!node.IsDefined()) return e;
  in.expect_map(node, path, {"floor", "half_spaces", "arena", "obstacles"});
  if (node["floor"].IsDefined()) {
    e.half_spaces.push_back(mc::floor_plane(in.number(node["floor"], path + ".floor")));
  }
  if (node["half_spaces"].IsDefined()) {
    const YAML::Node list = node["half_spaces"];
    const std::string lp = path + ".half_spaces";
    if (!list.IsSequence()) in.fail(list, lp, "expected a list of {point, normal} maps");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string ip = lp + "[" + std::to_string(i) + "]";
      in.expect_map(list[i], ip, {"point", "normal"});
      mc::HalfSpace h;
      h.point = vec3(in, in.required(list[i], ip, "point"), ip + ".point");
      h.normal = vec3(in, in.required(list[i], ip, "normal"), ip + ".normal");
      checked(in, list[i], ip, [&] { h.validate(ip.c_str()); });
      e.half_spaces.push_back(h);
    }
  }
  if (node["arena"].IsDefined()) {
    e.has_arena = true;
    e.arena = parse_box3(in, node["arena"], path + ".arena");
  }
  if (node["obstacles"].IsDefined()) {
    const YAML::Node list = node["obstacles"];
    const std::string lp = path + ".obstacles";
    if (!list.IsSequence()) in.fail(list, lp, "expected a list of {lower, upper} boxes");
    for (std::size_t i = 0; i < list.size(); ++i) {
      e.obstacles.push_back(parse_box3(in, list[i], lp + "[" + std::to_string(i) + "]"));
    }
  }
  return e;
}

// A goal moving on a Lissajous curve (kind lissajous): centre, amplitude, rate, phase.
PlanSpec::Lissajous parse_lissajous(const YamlReader& in, const YAML::Node& node,
                                    const std::string& path) {
  in.expect_map(node, path, {"kind", "centre", "amplitude", "rate", "phase"});
  PlanSpec::Lissajous l;
  l.centre = vec3(in, in.required(node, path, "centre"), path + ".centre");
  l.amplitude = vec3(in, in.required(node, path, "amplitude"), path + ".amplitude");
  l.rate = vec3(in, in.required(node, path, "rate"), path + ".rate");
  if (node["phase"].IsDefined()) l.phase = vec3(in, node["phase"], path + ".phase");
  return l;
}

void parse_goal(const YamlReader& in, const YAML::Node& node, const std::string& path,
                PlanSpec& s) {
  mc::Goal& goal = s.goal;
  const YAML::Node kn = node.IsMap() ? node["kind"] : YAML::Node();
  if (kn.IsDefined() && kn.IsScalar() && kn.Scalar() == "lissajous") {
    s.lissajous = parse_lissajous(in, node, path);
    goal = mc::Goal::moving_point(s.lissajous->centre, Vector3::Zero());
    return;
  }
  in.expect_map(node, path, {"kind", "position", "velocity", "acceleration", "region"});
  const std::string kind = in.choice(in.required(node, path, "kind"), path + ".kind",
                                     {"point", "moving", "stop", "region", "lissajous"});
  auto v3 = [&](const char* key, const Vector3& def) {
    return node[key].IsDefined() ? vec3(in, node[key], YamlReader::join(path, key)) : def;
  };
  const Vector3 zero = Vector3::Zero();
  if (kind == "point") {
    const Vector3 p = vec3(in, in.required(node, path, "position"), path + ".position");
    goal = node["acceleration"].IsDefined()
               ? mc::Goal::point(p, v3("velocity", zero), v3("acceleration", zero))
               : mc::Goal::point(p, v3("velocity", zero));
  } else if (kind == "moving") {
    goal =
        mc::Goal::moving_point(vec3(in, in.required(node, path, "position"), path + ".position"),
                               vec3(in, in.required(node, path, "velocity"), path + ".velocity"));
  } else if (kind == "stop") {
    goal = mc::Goal::stop(true);
  } else {
    goal = mc::Goal::region_at_rest(
        parse_box3(in, in.required(node, path, "region"), path + ".region"));
  }
}

// The `replanning` section: start, goal, loop timing and the replanner's settings.
void parse_replanning(const YamlReader& in, const YAML::Node& body, PlanSpec& s) {
  const std::string kind = "replanning";
  s.kind = PlanSpec::Kind::Replanning;
  in.expect_map(
      body, kind,
      {"start", "goal", "period", "duration", "min_duration", "max_duration", "num_durations",
       "duration_weight", "region_samples", "fallback", "stop_at", "test_all"});
  s.start = parse_state(in, body["start"], "replanning.start", false);
  parse_goal(in, in.required(body, kind, "goal"), "replanning.goal", s);
  if (body["stop_at"].IsDefined()) {
    const double t = in.number(body["stop_at"], "replanning.stop_at");
    if (!(t >= 0)) in.fail(body["stop_at"], "replanning.stop_at", "expected a time >= 0 s");
    s.stop_at = t;
  }
  if (body["test_all"].IsDefined()) {
    s.replanner.test_all = in.boolean(body["test_all"], "replanning.test_all");
  }
  if (body["period"].IsDefined()) s.period = positive(in, body["period"], "replanning.period");
  s.duration = positive(in, in.required(body, kind, "duration"), "replanning.duration");
  mc::ReplannerSettings& r = s.replanner;
  if (body["min_duration"].IsDefined()) {
    r.min_duration = positive(in, body["min_duration"], "replanning.min_duration");
  }
  if (body["max_duration"].IsDefined()) {
    r.max_duration = positive(in, body["max_duration"], "replanning.max_duration");
  }
  if (r.max_duration < r.min_duration) {
    const bool own = body["min_duration"].IsDefined();
    in.fail(own ? body["min_duration"] : body["max_duration"],
            own ? "replanning.min_duration" : "replanning.max_duration",
            "expected min_duration <= max_duration, got " + std::to_string(r.min_duration) + " > " +
                std::to_string(r.max_duration));
  }
  if (body["num_durations"].IsDefined()) {
    r.num_durations = in.integer(body["num_durations"], "replanning.num_durations");
    if (r.num_durations < 1)
      in.fail(body["num_durations"], "replanning.num_durations", "expected >= 1");
  }
  if (body["duration_weight"].IsDefined()) {
    r.duration_weight = in.number(body["duration_weight"], "replanning.duration_weight");
    if (r.duration_weight < 0)
      in.fail(body["duration_weight"], "replanning.duration_weight", "expected >= 0");
  }
  if (body["region_samples"].IsDefined()) {
    r.region_samples = in.integer(body["region_samples"], "replanning.region_samples");
    if (r.region_samples < 1)
      in.fail(body["region_samples"], "replanning.region_samples", "expected >= 1");
  }
  if (body["fallback"].IsDefined()) {
    const std::string f = in.choice(body["fallback"], "replanning.fallback",
                                    {"keep_last_feasible", "emergency_stop"});
    r.fallback = f == "emergency_stop" ? mc::ReplanFallback::EmergencyStop
                                       : mc::ReplanFallback::KeepLastFeasible;
  }
  r.min_section = s.min_section;
}

void parse_waypoints(const YamlReader& in, const YAML::Node& body, PlanSpec& s) {
  const char* kind = "waypoints";
  in.expect_map(body, kind, {"points", "durations", "order", "time_allocation", "scale_to_limits"});
  const YAML::Node pts = in.required(body, kind, "points");
  s.points = in.matrix(pts, "waypoints.points", -1, 3);
  if (s.points.rows() < 2) in.fail(pts, "waypoints.points", "expected at least 2 waypoints");
  const YAML::Node ta = body["time_allocation"];
  if (ta.IsDefined()) {
    in.expect_map(ta, "waypoints.time_allocation", {"time_weight"});
    s.time_weight = positive(in, in.required(ta, "waypoints.time_allocation", "time_weight"),
                             "waypoints.time_allocation.time_weight");
  }
  // The durations are required, unless the time allocation chooses them.
  const YAML::Node dur = s.time_weight ? body["durations"] : in.required(body, kind, "durations");
  if (dur.IsDefined()) {
    s.durations = in.vector(dur, "waypoints.durations", s.points.rows() - 1);
    if ((s.durations.array() <= 0).any())
      in.fail(dur, "waypoints.durations", "expected durations > 0");
  } else {
    s.durations.resize(s.points.rows() - 1);
    for (Index i = 0; i + 1 < s.points.rows(); ++i) {
      s.durations(i) = std::max(0.5, (s.points.row(i + 1) - s.points.row(i)).norm());
    }
  }
  if (body["order"].IsDefined()) {
    s.order = in.integer(body["order"], "waypoints.order");
    if (s.order < 2 || s.order > 5) {
      in.fail(body["order"], "waypoints.order", "expected 2..5 (3: minimum jerk, 4: minimum snap)");
    }
  }
  if (body["scale_to_limits"].IsDefined()) {
    s.scale_to_limits = in.boolean(body["scale_to_limits"], "waypoints.scale_to_limits");
  }
}

// The run is sampled every sample_time: a replanning period or duration below it, or more
// samples than trajectory.csv can sensibly hold, is refused here, before anything runs (a
// period of 1e-6 s had run for minutes into gigabytes; a duration of 1e-12 s had crashed).
void check_sampling(const YamlReader& in, const YAML::Node& root, const YAML::Node& body,
                    const PlanSpec& s) {
  constexpr double kMaxSamples = 1e7;
  const std::string dt = std::to_string(s.sample_time) + " s";
  if (s.kind == PlanSpec::Kind::Replanning) {
    if (body["period"].IsDefined() && s.period < s.sample_time) {
      in.fail(body["period"], "replanning.period",
              "expected at least sample_time = " + dt +
                  " (each plan is flown for one period, sampled every sample_time)");
    }
    if (s.duration < s.sample_time) {
      in.fail(body["duration"], "replanning.duration", "expected at least sample_time = " + dt);
    }
  }
  // (YAML::Node assignment writes into the node, so each is bound once.)
  const bool waypoints = s.kind == PlanSpec::Kind::Waypoints;
  const double total = waypoints ? s.durations.sum() : s.duration;
  const char* key = waypoints                             ? "waypoints.durations"
                    : s.kind == PlanSpec::Kind::Primitive ? "primitive.duration"
                                                          : "replanning.duration";
  const YAML::Node node = !waypoints                      ? body["duration"]
                          : body["durations"].IsDefined() ? body["durations"]
                                                          : body["points"];
  const double samples = total / s.sample_time;
  if (!(samples <= kMaxSamples)) {
    std::ostringstream os;
    os << "expected at most 1e7 samples (a row of trajectory.csv each), got " << total
       << " s at sample_time " << s.sample_time << " s = " << samples << " samples";
    // A sample time the file made tiny is the key to blame; else the duration.
    const bool blame_dt = root["sample_time"].IsDefined() && total / 0.01 <= kMaxSamples;
    in.fail(blame_dt ? root["sample_time"] : node, blame_dt ? "sample_time" : key, os.str());
  }
}

}  // namespace

const char* to_string(PlanSpec::Kind kind) noexcept {
  switch (kind) {
    case PlanSpec::Kind::Primitive: return "primitive";
    case PlanSpec::Kind::Waypoints: return "waypoints";
    case PlanSpec::Kind::Replanning: return "replanning";
  }
  return "unknown";
}

PlanSpec parse_plan(const std::string& text, const std::string& file) {
  PlanSpec s;
  s.file = file;
  YamlReader in(file, &s.locations);
  const YAML::Node root = in.parse(text);
  if (!root.IsDefined() || root.IsNull()) {
    throw ParseError(file, 1, 1, "empty file: expected a plan (vehicle, kind, ...)");
  }
  in.expect_map(root, "",
                {"name", "description", "kind", "vehicle", "environment", "sample_time",
                 "min_section", "primitive", "waypoints", "replanning"});
  s.name = root["name"].IsDefined() ? in.output_name(root["name"], "name")
                                    : std::filesystem::path(file).stem().string();
  if (root["description"].IsDefined()) s.description = in.text(root["description"], "description");
  const std::string kind =
      in.choice(in.required(root, "", "kind"), "kind", {"primitive", "waypoints", "replanning"});
  for (const char* other : {"primitive", "waypoints", "replanning"}) {
    if (kind != other && root[other].IsDefined()) {
      in.fail(root[other], other, "not used by a '" + kind + "' plan (remove it or change kind)");
    }
  }
  s.vehicle = parse_vehicle(in, root["vehicle"], "vehicle");
  s.environment = parse_environment(in, root["environment"], "environment");
  if (root["sample_time"].IsDefined())
    s.sample_time = positive(in, root["sample_time"], "sample_time");
  if (root["min_section"].IsDefined())
    s.min_section = positive(in, root["min_section"], "min_section");
  const YAML::Node body = in.required(root, "", kind.c_str());
  if (kind == "primitive") {
    s.kind = PlanSpec::Kind::Primitive;
    in.expect_map(body, kind, {"start", "end", "duration"});
    s.start = parse_state(in, body["start"], "primitive.start", false);
    s.end = parse_state(in, in.required(body, kind, "end"), "primitive.end", true);
    s.duration = positive(in, in.required(body, kind, "duration"), "primitive.duration");
  } else if (kind == "waypoints") {
    s.kind = PlanSpec::Kind::Waypoints;
    parse_waypoints(in, body, s);
  } else {
    parse_replanning(in, body, s);
  }
  check_sampling(in, root, body, s);
  return s;
}

PlanSpec load_plan(const std::filesystem::path& path) {
  return parse_plan(read_file(path), path.string());
}

bool is_plan_file(const std::filesystem::path& path) {
  const std::string file = path.string();
  YamlReader in(file, nullptr);
  const YAML::Node root = in.parse(read_file(path));
  if (!root.IsMap()) return false;
  // A flight scenario (io/flight.hpp) has a vehicle too.
  if (root["kind"].IsDefined() && root["kind"].IsScalar() && root["kind"].Scalar() == "flight") {
    return false;
  }
  // Without a plan kind, the plan sections decide; a file with a model is a scenario (whose
  // stray `vehicle:` is then reported as an unknown key of the scenario, at its line).
  if (!root["model"].IsDefined() &&
      (root["vehicle"].IsDefined() || root["primitive"].IsDefined() ||
       root["waypoints"].IsDefined() || root["replanning"].IsDefined())) {
    return true;
  }
  const YAML::Node kind = root["kind"];
  return kind.IsDefined() && kind.IsScalar() &&
         (kind.Scalar() == "primitive" || kind.Scalar() == "waypoints" ||
          kind.Scalar() == "replanning");
}

FileKind file_kind(const std::filesystem::path& path) {
  const std::string file = path.string();
  YamlReader in(file, nullptr);
  const YAML::Node root = in.parse(read_file(path));
  if (root.IsMap() && root["kind"].IsDefined()) {
    const YAML::Node kind = root["kind"];
    const std::string k = kind.IsScalar() ? kind.Scalar() : "";
    if (k == "flight") return FileKind::Flight;
    if (k == "primitive" || k == "waypoints" || k == "replanning") return FileKind::Plan;
    in.fail(kind, "kind",
            "expected flight, primitive, waypoints or replanning (a closed-loop scenario has "
            "no kind), got " +
                (kind.IsScalar() ? "'" + k + "'" : std::string("a list or a map")));
  }
  return is_plan_file(path) ? FileKind::Plan : FileKind::Scenario;
}

std::string describe(const PlanSpec& p) {
  std::ostringstream os;
  os << "plan         " << p.name << (p.description.empty() ? "" : ": " + p.description) << "\n";
  os << "kind         " << to_string(p.kind) << "\n";
  os << "vehicle      f in [" << p.vehicle.f_min << ", " << p.vehicle.f_max
     << "] m/s^2, |omega_xy| <= " << p.vehicle.omega_max << " rad/s"
     << "\n";
  if (p.vehicle.v_max > 0) os << "             |v| <= " << p.vehicle.v_max << " m/s\n";
  os << "environment  " << p.environment.half_spaces.size() << " half-space(s), "
     << p.environment.obstacles.size() << " obstacle(s)"
     << (p.environment.has_arena ? ", arena" : "") << "\n";
  switch (p.kind) {
    case PlanSpec::Kind::Primitive:
      os << "primitive    minimum-jerk (Mueller et al. 2015), T = " << p.duration
         << " s, end fixes " << (p.end.has_position ? "p " : "") << (p.end.has_velocity ? "v " : "")
         << (p.end.has_acceleration ? "a" : "") << "\n";
      break;
    case PlanSpec::Kind::Waypoints:
      os << "waypoints    " << p.points.rows() << " points, order " << p.order
         << (p.order == 3   ? " (minimum jerk)"
             : p.order == 4 ? " (minimum snap)"
                            : "")
         << ", " << p.durations.sum() << " s\n";
      break;
    case PlanSpec::Kind::Replanning:
      os << "replanning   every " << p.period << " s for " << p.duration << " s, candidates "
         << p.replanner.num_durations << " durations in [" << p.replanner.min_duration << ", "
         << p.replanner.max_duration << "] s, fallback " << mc::to_string(p.replanner.fallback)
         << "\n";
      break;
  }
  os << "output       sampled every " << p.sample_time << " s\n";
  return os.str();
}

}  // namespace trackmpc::io
