// Flight scenario files: YAML -> io::FlightScenario (the library's flight settings). See
// docs/scenarios.md, "Flight scenarios".
#include "trackmpc/io/flight.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "io/scenario_detail.hpp"
#include "io/yaml_reader.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::io {
namespace {

using detail::forbid_others;
using detail::YamlReader;
using Kind = FlightPlannerSpec::Kind;

std::string read_text(const std::filesystem::path& path) {
  return detail::read_input_file(path);
}

double positive(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  const double v = in.number(node, path);
  if (!(v > 0)) in.fail(node, path, "expected a positive number");
  return v;
}

Vector3 point(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  return in.vector(node, path, 3);
}

// Three non-negative numbers (a scalar is broadcast to every axis).
Vector3 per_axis(const YamlReader& in, const YAML::Node& node, const std::string& path,
                 bool strictly_positive) {
  Vector3 v = in.vector(node, path, 3, true);
  if (strictly_positive && !(v.array() > 0).all()) {
    in.fail(node, path, "expected positive numbers (one, or one per axis x, y, z)");
  }
  if (!(v.array() >= 0).all()) {
    in.fail(node, path, "expected numbers >= 0 (one, or one per axis x, y, z)");
  }
  return v;
}

std::uint64_t seed(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  const int s = in.integer(node, path);
  if (s < 0) in.fail(node, path, "expected an integer >= 0");
  return static_cast<std::uint64_t>(s);
}

// vehicle: preset, model error, wind, measurement noise (into the FlightSettings).
void parse_vehicle(const YamlReader& in, const YAML::Node& node, const std::string& path,
                   FlightScenario& s) {
  s.airframe = multicopter::Airframe::quadrotor_1kg();
  if (!node.IsDefined()) return;
  in.expect_map(node, path,
                {"preset", "mass_scale", "inertia_scale", "thrust_scale", "wind", "noise"});
  auto key = [&](const char* k) { return YamlReader::join(path, k); };
  if (node["preset"].IsDefined()) {
    s.preset = in.choice(node["preset"], key("preset"), {"quadrotor_1kg", "crazyflie2"});
    if (s.preset == "crazyflie2") s.airframe = multicopter::Airframe::crazyflie2();
  }
  sim::FlightSettings& f = s.flight;
  if (node["mass_scale"].IsDefined())
    f.mass_scale = positive(in, node["mass_scale"], key("mass_scale"));
  if (node["inertia_scale"].IsDefined()) {
    f.inertia_scale = positive(in, node["inertia_scale"], key("inertia_scale"));
  }
  if (node["thrust_scale"].IsDefined()) {
    f.thrust_scale = positive(in, node["thrust_scale"], key("thrust_scale"));
  }
  if (const YAML::Node w = node["wind"]; w.IsDefined()) {
    const std::string wp = key("wind");
    in.expect_map(w, wp, {"mean", "gust_stddev", "gust_time_constant", "seed"});
    sim::WindSettings& ws = f.vehicle.wind;
    if (w["mean"].IsDefined()) ws.mean = point(in, w["mean"], YamlReader::join(wp, "mean"));
    if (w["gust_stddev"].IsDefined()) {
      ws.gust_stddev = per_axis(in, w["gust_stddev"], YamlReader::join(wp, "gust_stddev"), false);
    }
    if (w["gust_time_constant"].IsDefined()) {
      ws.gust_time_constant =
          per_axis(in, w["gust_time_constant"], YamlReader::join(wp, "gust_time_constant"), true);
    }
    if (w["seed"].IsDefined()) ws.seed = seed(in, w["seed"], YamlReader::join(wp, "seed"));
  }
  if (const YAML::Node n = node["noise"]; n.IsDefined()) {
    const std::string np = key("noise");
    in.expect_map(n, np, {"position_noise", "velocity_noise", "seed"});
    if (n["position_noise"].IsDefined()) {
      f.vehicle.position_noise_stddev =
          per_axis(in, n["position_noise"], YamlReader::join(np, "position_noise"), false);
    }
    if (n["velocity_noise"].IsDefined()) {
      f.vehicle.velocity_noise_stddev =
          per_axis(in, n["velocity_noise"], YamlReader::join(np, "velocity_noise"), false);
    }
    if (n["seed"].IsDefined())
      f.vehicle.noise_seed = seed(in, n["seed"], YamlReader::join(np, "seed"));
  }
}

// The replanning planner's moving goal: `circle: {centre, radius, rate}`.
void parse_goal(const YamlReader& in, const YAML::Node& node, const std::string& path,
                FlightPlannerSpec& p) {
  in.expect_map(node, path, {"circle"});
  const std::string cp = YamlReader::join(path, "circle");
  const YAML::Node c = in.required(node, path, "circle");
  in.expect_map(c, cp, {"centre", "radius", "rate"});
  if (c["centre"].IsDefined())
    p.goal_centre = point(in, c["centre"], YamlReader::join(cp, "centre"));
  if (c["radius"].IsDefined()) {
    const std::string rp = YamlReader::join(cp, "radius");
    p.goal_radius = in.number(c["radius"], rp);
    if (!(p.goal_radius >= 0)) in.fail(c["radius"], rp, "expected a radius >= 0 m");
  }
  if (c["rate"].IsDefined()) p.goal_rate = in.number(c["rate"], YamlReader::join(cp, "rate"));
}

void parse_planner_kind(const YamlReader& in, const YAML::Node& node, const std::string& path,
                        FlightPlannerSpec& p) {
  auto key = [&](const char* k) { return YamlReader::join(path, k); };
  switch (p.kind) {
    case Kind::FigureEight: {
      if (node["centre"].IsDefined()) p.centre = point(in, node["centre"], key("centre"));
      if (node["a"].IsDefined()) p.a = positive(in, node["a"], key("a"));
      if (node["b"].IsDefined()) p.b = positive(in, node["b"], key("b"));
      if (node["points"].IsDefined()) {
        p.points = in.integer(node["points"], key("points"));
        if (p.points < 4) in.fail(node["points"], key("points"), "expected an integer >= 4");
      }
      break;
    }
    case Kind::RaceCourse:
      if (node["start"].IsDefined()) p.start = point(in, node["start"], key("start"));
      break;
    case Kind::Waypoints: {
      const YAML::Node pts = in.required(node, path, "points");
      p.waypoints = in.matrix(pts, key("points"), -1, 3).transpose();
      if (p.waypoints.cols() < 2) in.fail(pts, key("points"), "expected at least 2 waypoints");
      break;
    }
    case Kind::Hover:
      if (node["position"].IsDefined()) p.position = point(in, node["position"], key("position"));
      break;
    case Kind::Replanning:
      parse_goal(in, in.required(node, path, "goal"), key("goal"), p);
      if (node["max_duration"].IsDefined()) {
        p.replanner.max_duration = positive(in, node["max_duration"], key("max_duration"));
      }
      break;
  }
  if (node["aggressiveness"].IsDefined()) {
    p.minimum_snap.aggressiveness = positive(in, node["aggressiveness"], key("aggressiveness"));
  }
}

FlightPlannerSpec parse_planner(const YamlReader& in, const YAML::Node& node,
                                const std::string& path) {
  FlightPlannerSpec p;
  in.expect_map(node, path,
                {"kind", "centre", "a", "b", "points", "start", "aggressiveness", "position",
                 "goal", "max_duration"});
  const std::string kind =
      in.choice(in.required(node, path, "kind"), YamlReader::join(path, "kind"),
                {"figure_eight", "race_course", "waypoints", "hover", "replanning"});
  const std::string what = "a '" + kind + "' planner";
  if (kind == "figure_eight") {
    p.kind = Kind::FigureEight;
    forbid_others(in, node, path, what, {"kind", "centre", "a", "b", "points", "aggressiveness"});
  } else if (kind == "race_course") {
    p.kind = Kind::RaceCourse;
    forbid_others(in, node, path, what, {"kind", "start", "aggressiveness"});
  } else if (kind == "waypoints") {
    p.kind = Kind::Waypoints;
    forbid_others(in, node, path, what, {"kind", "points", "aggressiveness"});
  } else if (kind == "hover") {
    p.kind = Kind::Hover;
    forbid_others(in, node, path, what, {"kind", "position"});
  } else {
    p.kind = Kind::Replanning;
    forbid_others(in, node, path, what, {"kind", "goal", "max_duration"});
  }
  parse_planner_kind(in, node, path, p);
  return p;
}

// controller.translational: the outer model's limits (validated by the library at set-up).
void parse_translational(const YamlReader& in, const YAML::Node& node, const std::string& path,
                         multicopter::TranslationalSettings& t) {
  in.expect_map(node, path,
                {"tilt_max", "thrust_fraction", "velocity_max", "cone_facets",
                 "terminal_cone_facets", "sample_time"});
  auto key = [&](const char* k) { return YamlReader::join(path, k); };
  if (node["tilt_max"].IsDefined()) t.tilt_max = positive(in, node["tilt_max"], key("tilt_max"));
  if (node["thrust_fraction"].IsDefined()) {
    t.thrust_fraction = positive(in, node["thrust_fraction"], key("thrust_fraction"));
  }
  if (node["velocity_max"].IsDefined()) {
    t.velocity_max = positive(in, node["velocity_max"], key("velocity_max"));
  }
  if (node["cone_facets"].IsDefined()) {
    t.cone_facets = in.integer(node["cone_facets"], key("cone_facets"));
    if (t.cone_facets < 3)
      in.fail(node["cone_facets"], key("cone_facets"), "expected an integer >= 3");
  }
  if (node["terminal_cone_facets"].IsDefined()) {
    t.terminal_cone_facets = in.integer(node["terminal_cone_facets"], key("terminal_cone_facets"));
    if (t.terminal_cone_facets != 0 && t.terminal_cone_facets < 3) {
      in.fail(node["terminal_cone_facets"], key("terminal_cone_facets"),
              "expected 0 (the stage polygon) or an integer >= 3");
    }
  }
  if (node["sample_time"].IsDefined()) {
    t.sample_time = positive(in, node["sample_time"], key("sample_time"));
  }
}

// controller.pid: the cascade's gains (multicopter::PositionPidSettings).
void parse_pid(const YamlReader& in, const YAML::Node& node, const std::string& path,
               multicopter::PositionPidSettings& p) {
  in.expect_map(node, path,
                {"position_gain", "velocity_gain", "velocity_integral", "velocity_derivative",
                 "integral_max", "feed_forward"});
  auto gain = [&](const char* k, Vector3& out) {
    if (node[k].IsDefined()) out = per_axis(in, node[k], YamlReader::join(path, k), false);
  };
  gain("position_gain", p.position_gain);
  gain("velocity_gain", p.velocity_gain);
  gain("velocity_integral", p.velocity_integral);
  gain("velocity_derivative", p.velocity_derivative);
  if (node["integral_max"].IsDefined()) {
    const std::string ip = YamlReader::join(path, "integral_max");
    p.integral_max = in.number(node["integral_max"], ip);
    if (!(p.integral_max >= 0)) in.fail(node["integral_max"], ip, "expected a number >= 0");
  }
  if (node["feed_forward"].IsDefined()) {
    p.feed_forward = in.boolean(node["feed_forward"], YamlReader::join(path, "feed_forward"));
  }
}

// The MPCs' terminal ingredients: terminal (invariant_set | equality), lambda, the terminal law's
// LQR weights (both or neither).
void parse_terminal_keys(const YamlReader& in, const YAML::Node& node, const std::string& path,
                         sim::FlightControllerSettings& c) {
  auto key = [&](const char* k) { return YamlReader::join(path, k); };
  if (node["terminal"].IsDefined()) {
    const std::string t =
        in.choice(node["terminal"], key("terminal"), {"invariant_set", "equality"});
    c.terminal = t == "equality" ? mpc::TerminalKind::Equality : mpc::TerminalKind::InvariantSet;
  }
  if (node["lambda"].IsDefined()) {
    c.lambda = in.number(node["lambda"], key("lambda"));
    if (!(c.lambda > 0.0 && c.lambda < 1.0)) {
      in.fail(node["lambda"], key("lambda"), "expected a number in (0, 1)");
    }
  }
  const YAML::Node qf = node["terminal_state_weight"], rf = node["terminal_input_weight"];
  if (qf.IsDefined() != rf.IsDefined()) {
    const YAML::Node& given = qf.IsDefined() ? qf : rf;
    in.fail(given, key(qf.IsDefined() ? "terminal_state_weight" : "terminal_input_weight"),
            "expected both terminal_state_weight and terminal_input_weight (the terminal law's "
            "LQR weights), or neither (the stage weights)");
  }
  if (qf.IsDefined()) {
    c.terminal_state_weight = per_axis(in, qf, key("terminal_state_weight"), true);
    c.terminal_input_weight = positive(in, rf, key("terminal_input_weight"));
  }
  if (node["qp_coordinates"].IsDefined()) {
    c.qp_coordinates = detail::enum_choice(
        in, node["qp_coordinates"], key("qp_coordinates"),
        {mpc::QpCoordinates::Auto, mpc::QpCoordinates::Inputs, mpc::QpCoordinates::TerminalState});
  }
}

void parse_mpc_keys(const YamlReader& in, const YAML::Node& node, const std::string& path,
                    sim::FlightControllerSettings& c) {
  auto key = [&](const char* k) { return YamlReader::join(path, k); };
  if (node["horizon"].IsDefined()) {
    const int N = in.integer(node["horizon"], key("horizon"));
    if (N < 1)
      in.fail(node["horizon"], key("horizon"),
              "expected a horizon N >= 1, got " + std::to_string(N));
    c.horizon = N;
  }
  if (node["disturbance_model"].IsDefined()) {
    c.disturbance_model = in.boolean(node["disturbance_model"], key("disturbance_model"));
  }
  if (node["preview"].IsDefined()) c.preview = in.boolean(node["preview"], key("preview"));
  auto weight3 = [&](const char* k, Vector3& out) {
    if (node[k].IsDefined()) out = per_axis(in, node[k], key(k), false);
  };
  weight3("state_weight", c.state_weight);
  weight3("preview_weight", c.preview_weight);
  if (node["input_weight"].IsDefined()) {
    c.input_weight = positive(in, node["input_weight"], key("input_weight"));
  }
  if (node["offset_weight"].IsDefined()) {
    c.offset_weight = positive(in, node["offset_weight"], key("offset_weight"));
  }
  parse_terminal_keys(in, node, path, c);
}

sim::FlightControllerSettings parse_flight_controller(const YamlReader& in, const YAML::Node& node,
                                                      const std::string& path) {
  sim::FlightControllerSettings c;
  if (!node.IsDefined()) return c;
  in.expect_map(
      node, path,
      {"kind", "horizon", "disturbance_model", "preview", "state_weight", "preview_weight",
       "input_weight", "offset_weight", "terminal", "lambda", "terminal_state_weight",
       "terminal_input_weight", "qp_coordinates", "translational", "pid"});
  if (node["kind"].IsDefined()) {
    const std::string kp = YamlReader::join(path, "kind");
    c.kind = sim::flight_controller_kind(
        in.choice(node["kind"], kp, {"mpc_for_tracking", "tracking_mpc", "pid"}));
  }
  const std::string what = std::string("a '") + sim::to_string(c.kind) + "' controller";
  if (c.kind == sim::FlightControllerKind::Pid) {
    forbid_others(in, node, path, what, {"kind", "translational", "pid"});
  } else if (c.kind == sim::FlightControllerKind::TrackingMpc) {
    // No artificial reference: no offset cost.
    forbid_others(in, node, path, what,
                  {"kind", "horizon", "disturbance_model", "preview", "state_weight",
                   "preview_weight", "input_weight", "terminal", "lambda", "terminal_state_weight",
                   "terminal_input_weight", "translational"});
  } else {
    forbid_others(
        in, node, path, what,
        {"kind", "horizon", "disturbance_model", "preview", "state_weight", "preview_weight",
         "input_weight", "offset_weight", "terminal", "lambda", "terminal_state_weight",
         "terminal_input_weight", "qp_coordinates", "translational"});
  }
  parse_mpc_keys(in, node, path, c);
  if (node["translational"].IsDefined()) {
    parse_translational(in, node["translational"], YamlReader::join(path, "translational"),
                        c.translational);
  }
  if (node["pid"].IsDefined()) parse_pid(in, node["pid"], YamlReader::join(path, "pid"), c.pid);
  return c;
}

}  // namespace

const char* to_string(FlightPlannerSpec::Kind kind) noexcept {
  switch (kind) {
    case Kind::FigureEight: return "figure_eight";
    case Kind::RaceCourse: return "race_course";
    case Kind::Waypoints: return "waypoints";
    case Kind::Hover: return "hover";
    case Kind::Replanning: return "replanning";
  }
  return "unknown";
}

SourceLocation FlightScenario::locate(const std::string& key_path) const {
  std::string p = key_path;
  while (true) {
    const auto it = locations.find(p);
    if (it != locations.end()) return it->second;
    if (p.empty()) return {};
    const auto cut = p.find_last_of(".[");
    p = cut == std::string::npos ? std::string() : p.substr(0, cut);
  }
}

bool is_flight_file(const std::filesystem::path& path) {
  YamlReader in(path.string(), nullptr);
  const YAML::Node root = in.parse(read_text(path));
  if (!root.IsMap()) return false;
  const YAML::Node kind = root["kind"];
  return kind.IsDefined() && kind.IsScalar() && kind.Scalar() == "flight";
}

namespace {

// `expect:` of a flight: the range of failed controller steps (default: none).
ExpectedRange parse_flight_expect(const YamlReader& in, const YAML::Node& node) {
  if (!node.IsDefined()) return ExpectedRange{-std::numeric_limits<double>::infinity(), 0.0};
  in.expect_map(node, "expect", {"failed_steps"});
  return detail::parse_range(in, in.required(node, "expect", "failed_steps"),
                             "expect.failed_steps");
}

// One flight from its root map: the file itself, or a variant completed with the file's
// sections (detail::variant_roots).
FlightScenario parse_flight_root(const YamlReader& in, const YAML::Node& root,
                                 const std::string& file,
                                 std::map<std::string, SourceLocation>& locations) {
  FlightScenario s;
  s.file = file;
  in.expect_map(root, "",
                {"kind", "name", "description", "vehicle", "planner", "controller", "duration",
                 "start", "expect", "variants"});
  locations[""] = {root.Mark().line + 1, root.Mark().column + 1};
  in.choice(in.required(root, "", "kind"), "kind", {"flight"});
  s.name = root["name"].IsDefined() ? in.output_name(root["name"], "name")
                                    : std::filesystem::path(file).stem().string();
  if (root["description"].IsDefined()) s.description = in.text(root["description"], "description");
  parse_vehicle(in, root["vehicle"], "vehicle", s);
  s.planner = parse_planner(in, in.required(root, "", "planner"), "planner");
  s.controller = parse_flight_controller(in, root["controller"], "controller");
  // The inner loop runs at the outer model's rate (FlightPlantSettings::sample_time).
  s.flight.inner.sample_time = s.controller.translational.sample_time;
  if (root["duration"].IsDefined()) {
    s.flight.duration = positive(in, root["duration"], "duration");
    s.has_duration = true;
  } else if (s.planner.kind == Kind::Hover || s.planner.kind == Kind::Replanning) {
    in.fail(root, "duration",
            std::string("missing key 'duration' (a '") + to_string(s.planner.kind) +
                "' planner has no plan duration to default to)");
  }
  if (root["start"].IsDefined()) {
    s.flight.start = point(in, root["start"], "start");
    s.has_start = true;
  }
  s.expect_failed_steps = parse_flight_expect(in, root["expect"]);
  return s;
}

}  // namespace

FlightScenario parse_flight_scenario(const std::string& text, const std::string& file) {
  std::map<std::string, SourceLocation> locations;
  YamlReader in(file, &locations);
  const YAML::Node root = in.parse(text);
  if (!root.IsDefined() || root.IsNull()) {
    throw ParseError(file, 1, 1, "empty file: expected a flight scenario (kind: flight, ...)");
  }
  FlightScenario s = parse_flight_root(in, root, file, locations);
  // A variant flies the file's vehicle, plan and controller with its own sections in place.
  for (const detail::VariantRoot& v :
       detail::variant_roots(in, root,
                             {"name", "description", "vehicle", "planner", "controller", "duration",
                              "start", "expect"})) {
    std::map<std::string, SourceLocation> vl;
    YamlReader vin(file, &vl);
    FlightScenario f =
        detail::in_variant(v.name, [&] { return parse_flight_root(vin, v.root, file, vl); });
    f.name = s.name;
    f.variant = v.name;
    f.variant_description = v.description;
    f.locations = std::move(vl);
    f.locations[""] = v.location;
    s.variants.push_back(std::move(f));
  }
  s.locations = std::move(locations);
  return s;
}

FlightScenario load_flight_scenario(const std::filesystem::path& path) {
  return parse_flight_scenario(read_text(path), path.string());
}

}  // namespace trackmpc::io
