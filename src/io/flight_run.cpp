// Flight scenario -> plan + flight stack + sim::Flight (one set-up, shared by check and run) ->
// flown -> trace.csv and summary.json (kind "flight").
#include <cmath>
#include <iomanip>
#include <sstream>

#include "io/json_util.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io/flight.hpp"
#include "trackmpc/io/run.hpp"
#include "trackmpc/io/write.hpp"

namespace trackmpc::io {
namespace {

using nlohmann::json;
using Kind = FlightPlannerSpec::Kind;

// The part being set up when the library threw: what its argument names mean in the file.
enum class Part { Plan, Controller, Flight };

bool one_of(const std::string& name, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    if (name == n) return true;
  }
  return false;
}

// The file key of a library argument name; `fallback` when the name is not known.
std::string flight_key(Part part, const std::string& arg, const std::string& fallback) {
  std::string name = arg.rfind("settings.", 0) == 0 ? arg.substr(9) : arg;
  if (part == Part::Plan) {
    if (one_of(name, {"points", "a"})) return "planner." + name;
    if (name == "aggressiveness") return "planner.aggressiveness";
    if (name == "waypoints") return "planner.points";
    if (name == "max_duration" || arg == "ReplannerSettings.max_duration") {
      return "planner.max_duration";
    }
    if (name == "goal") return "planner.goal";
    return fallback;
  }
  if (part == Part::Controller) {
    const std::string t = name.rfind("translational.", 0) == 0 ? name.substr(14) : name;
    if (one_of(t, {"tilt_max", "thrust_fraction", "velocity_max", "cone_facets", "sample_time"})) {
      return "controller.translational." + t;
    }
    if (one_of(name, {"position_gain", "velocity_gain", "velocity_integral", "velocity_derivative",
                      "integral_max"})) {
      return "controller.pid." + name;
    }
    if (name == "horizon") return "controller.horizon";
    if (one_of(name, {"Q", "R", "Q_preview", "Q_s", "lambda"})) return "controller";
    return fallback;
  }
  if (one_of(name, {"duration", "start"})) return name;
  if (one_of(name, {"mass_scale", "inertia_scale", "thrust_scale"})) return "vehicle." + name;
  if (name.rfind("wind", 0) == 0) return "vehicle.wind";
  if (name.find("noise") != std::string::npos) return "vehicle.noise";
  return fallback;
}

// Runs one step of the set-up; what the library throws becomes a SetUpError at the file key.
template <typename F>
auto located(const FlightScenario& s, Part part, const std::string& fallback, F&& f)
    -> decltype(f()) {
  std::string key = fallback, what;
  try {
    return f();
  } catch (const ParseError&) {
    throw;
  } catch (const InvalidArgument& e) {
    key = flight_key(part, e.argument(), fallback);
    what = e.what();
    const std::string prefix = e.argument() + ": ";
    if (key != fallback && what.compare(0, prefix.size(), prefix) == 0) {
      what = what.substr(prefix.size());
    }
  } catch (const Error& e) {
    what = e.what();
  }
  if (!s.has_key(key)) what += " (" + key + " is not in the file: the default applies)";
  const SourceLocation loc = s.locate(key);
  throw SetUpError(s.file, loc.line, loc.column, key, what);
}

Matrix course_of(const FlightPlannerSpec& p) {
  switch (p.kind) {
    case Kind::FigureEight: return multicopter::figure_eight(p.centre, p.a, p.b, p.points);
    case Kind::RaceCourse: return multicopter::race_course(p.start);
    default: return p.waypoints;
  }
}

Vector hover_reference(const Vector3& position) {
  Vector r = Vector::Zero(9);
  r.head<3>() = position;
  return r;
}

// The plan (or the replanner) and the flight over the stack.
void set_up_reference_and_flight(const FlightScenario& s, FlightSetUp& out) {
  const FlightPlannerSpec& p = s.planner;
  sim::FlightSettings& fs = out.settings;
  fs = s.flight;
  const double dt = s.controller.translational.sample_time;
  if (p.kind == Kind::Hover || p.kind == Kind::Replanning) {
    if (!s.has_start) fs.start = p.kind == Kind::Hover ? p.position : p.goal_centre;
    if (p.kind == Kind::Hover) {
      out.flight = located(s, Part::Flight, "planner", [&] {
        return std::make_unique<sim::Flight>(
            s.airframe, *out.stack, mpc::Reference::constant(hover_reference(p.position)), fs);
      });
      return;
    }
    located(s, Part::Plan, "planner", [&] {
      out.replanner = std::make_unique<multicopter::Replanner>(
          out.stack->design.limits, multicopter::Environment{}, p.replanner);
      out.source = std::make_unique<sim::ReplanningReference>(
          *out.replanner, sim::MovingGoal::circle(p.goal_centre, p.goal_radius, p.goal_rate),
          fs.start);
    });
    out.flight = located(s, Part::Flight, "planner", [&] {
      return std::make_unique<sim::Flight>(s.airframe, *out.stack, *out.source, fs);
    });
    return;
  }
  out.plan = located(s, Part::Plan, "planner", [&] {
    return multicopter::minimum_snap_plan(course_of(p), out.stack->design.limits, p.minimum_snap);
  });
  const Matrix w = course_of(p);
  if (!s.has_start) fs.start = w.col(0);
  if (!s.has_duration) fs.duration = out.plan->trajectory.total_duration() + 2.0;
  const mpc::Reference ref = located(s, Part::Plan, "planner", [&] {
    return sim::flat_reference(out.plan->trajectory, dt, fs.duration);
  });
  out.flight = located(s, Part::Flight, "planner", [&] {
    return std::make_unique<sim::Flight>(s.airframe, *out.stack, ref, fs);
  });
}

// A variant's set-up step: its errors say which variant they concern.
template <typename F>
auto detail_in_variant(const std::string& name, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const SetUpError& e) {
    const std::string prefix = e.file() + ":" + std::to_string(e.line()) + ":" +
                               std::to_string(e.column()) + ": " + e.key() + ": ";
    throw SetUpError(e.file(), e.line(), e.column(), e.key(),
                     std::string(e.what()).substr(prefix.size()) + " (in variant '" + name + "')");
  }
}

json vec3_json(const Vector3& v) {
  return json::array({v.x(), v.y(), v.z()});
}

// The scenario as understood (defaults filled in, duration and start resolved).
json flight_scenario_json(const FlightScenario& s, const sim::FlightSettings& fs) {
  const FlightPlannerSpec& p = s.planner;
  const sim::FlightControllerSettings& c = s.controller;
  const multicopter::TranslationalSettings& t = c.translational;
  json planner = {{"kind", to_string(p.kind)}};
  switch (p.kind) {
    case Kind::FigureEight:
      planner.update(
          {{"centre", vec3_json(p.centre)}, {"a", p.a}, {"b", p.b}, {"points", p.points}});
      break;
    case Kind::RaceCourse: planner["start"] = vec3_json(p.start); break;
    case Kind::Waypoints: planner["points"] = detail::mat_json(p.waypoints.transpose()); break;
    case Kind::Hover: planner["position"] = vec3_json(p.position); break;
    case Kind::Replanning:
      planner["goal"] = {{"circle",
                          {{"centre", vec3_json(p.goal_centre)},
                           {"radius", p.goal_radius},
                           {"rate", p.goal_rate}}}};
      planner["max_duration"] = p.replanner.max_duration;
      break;
  }
  if (p.kind != Kind::Hover && p.kind != Kind::Replanning) {
    planner["aggressiveness"] = p.minimum_snap.aggressiveness;
  }
  json controller = {{"kind", sim::to_string(c.kind)},
                     {"translational",
                      {{"tilt_max", t.tilt_max},
                       {"thrust_fraction", t.thrust_fraction},
                       {"velocity_max", t.velocity_max},
                       {"cone_facets", t.cone_facets},
                       {"terminal_cone_facets", t.terminal_cone_facets},
                       {"sample_time", t.sample_time}}}};
  if (c.kind == sim::FlightControllerKind::Pid) {
    controller["pid"] = {{"position_gain", vec3_json(c.pid.position_gain)},
                         {"velocity_gain", vec3_json(c.pid.velocity_gain)},
                         {"velocity_integral", vec3_json(c.pid.velocity_integral)},
                         {"velocity_derivative", vec3_json(c.pid.velocity_derivative)},
                         {"integral_max", c.pid.integral_max},
                         {"feed_forward", c.pid.feed_forward}};
  } else {
    controller.update(
        {{"horizon", c.horizon},
         {"disturbance_model", c.disturbance_model},
         {"preview", c.preview},
         {"state_weight", vec3_json(c.state_weight)},
         {"preview_weight", vec3_json(c.preview_weight)},
         {"input_weight", c.input_weight},
         {"offset_weight", c.offset_weight},
         {"terminal", c.terminal == mpc::TerminalKind::Equality ? "equality" : "invariant_set"},
         {"lambda", c.lambda},
         {"terminal_state_weight", vec3_json(c.terminal_state_weight)},
         {"terminal_input_weight", c.terminal_input_weight},
         {"qp_coordinates", file_name(c.qp_coordinates)}});
    if (c.kind == sim::FlightControllerKind::TrackingMpc) {
      controller.erase("offset_weight");
      controller.erase("qp_coordinates");
    }
  }
  const sim::MulticopterPlantSettings& v = fs.vehicle;
  json vehicle = {{"preset", s.preset},
                  {"mass_scale", fs.mass_scale},
                  {"inertia_scale", fs.inertia_scale},
                  {"thrust_scale", fs.thrust_scale},
                  {"wind",
                   {{"mean", vec3_json(v.wind.mean)},
                    {"gust_stddev", vec3_json(v.wind.gust_stddev)},
                    {"gust_time_constant", vec3_json(v.wind.gust_time_constant)},
                    {"seed", v.wind.seed}}},
                  {"noise",
                   {{"position_noise", vec3_json(v.position_noise_stddev)},
                    {"velocity_noise", vec3_json(v.velocity_noise_stddev)},
                    {"seed", v.noise_seed}}}};
  return {{"kind", "flight"},         {"name", s.name},          {"description", s.description},
          {"file", s.file},           {"vehicle", vehicle},      {"planner", planner},
          {"controller", controller}, {"duration", fs.duration}, {"start", vec3_json(fs.start)}};
}

}  // namespace

namespace {
json flight_metrics(const sim::FlightMetrics& m) {
  return {{"samples", m.samples},
          {"rms_position_error_m", m.rms_position_error},
          {"max_position_error_m", m.max_position_error},
          {"final_position_error_m", m.final_position_error},
          {"saturated_time_s", m.saturated_time},
          {"max_tilt_rad", m.max_tilt},
          {"max_body_rate_xy_rad_s", m.max_body_rate_xy},
          {"max_thrust_n", m.max_thrust},
          {"failed_steps", m.failed_steps},
          {"fallback_steps", m.fallback_steps},
          {"solve_time_median_us", m.solve_time_median_us},
          {"solve_time_max_us", m.solve_time_max_us},
          {"rms_disturbance_error", m.rms_disturbance_error}};
}

}  // namespace

std::string flight_metrics_json(const sim::FlightMetrics& m) {
  return flight_metrics(m).dump();
}

std::string flight_trace_csv(const sim::Flight& f) {
  const sim::Trace& tr = f.trace();
  std::ostringstream os;
  os << std::setprecision(10)
     << "t,x,y,z,x_ref,y_ref,z_ref,error,d_hat_x,d_hat_y,d_hat_z,d_x,d_y,d_z,tilt,rate_xy,"
        "thrust,saturated_steps,status\n";
  for (Index k = 0; k < tr.size(); ++k) {
    const sim::FlightDiagnostics& d = f.diagnostics()[static_cast<std::size_t>(k)];
    const Vector3 p = tr.x.row(k).head<3>().transpose(), r = tr.r.row(k).head<3>().transpose();
    const Vector3 dh = tr.nd() == 3 ? Vector3(tr.d_hat.row(k).transpose()) : Vector3::Zero();
    os << tr.time(k) << "," << p.x() << "," << p.y() << "," << p.z() << "," << r.x() << "," << r.y()
       << "," << r.z() << "," << (p - r).norm() << "," << dh.x() << "," << dh.y() << "," << dh.z()
       << "," << d.disturbance.x() << "," << d.disturbance.y() << "," << d.disturbance.z() << ","
       << d.tilt << "," << d.body_rate_xy << "," << d.thrust << "," << d.saturated_steps << ","
       << to_string(tr.status[static_cast<std::size_t>(k)]) << "\n";
  }
  return os.str();
}

FlightSetUp set_up_flight(const FlightScenario& s, FlightStacks* stacks) {
  FlightSetUp out;
  // The stack depends on the airframe preset and the controller's settings only.
  const std::string key = s.preset + flight_scenario_json(s, s.flight)["controller"].dump();
  if (stacks != nullptr) {
    const auto it = stacks->find(key);
    if (it != stacks->end()) out.stack = it->second;
  }
  if (!out.stack) {
    out.stack = located(s, Part::Controller, "controller", [&] {
      return std::make_shared<sim::FlightStack>(sim::make_flight_stack(s.airframe, s.controller));
    });
    if (stacks != nullptr) (*stacks)[key] = out.stack;
  }
  set_up_reference_and_flight(s, out);
  return out;
}

void check_flight(const FlightScenario& s) {
  FlightStacks stacks;
  (void)set_up_flight(s, &stacks);
  for (const FlightScenario& v : s.variants) {
    detail_in_variant(v.variant, [&] { (void)set_up_flight(v, &stacks); });
  }
}

FlightRunResult run_flight(const FlightScenario& s, FlightStacks* stacks) {
  FlightSetUp setup = set_up_flight(s, stacks);
  setup.flight->run();
  FlightRunResult out;
  out.metrics = setup.flight->metrics();
  Expectations expect;
  expect.failed_steps = s.expect_failed_steps;
  TraceStatistics st;
  st.failed_steps = out.metrics.failed_steps;
  out.unmet = unmet_expectations(expect, st);
  out.trace_csv = flight_trace_csv(*setup.flight);
  const multicopter::TranslationalDesign& d = setup.stack->design;
  json summary = {{"kind", "flight"},
                  {"name", s.name},
                  {"scenario", flight_scenario_json(s, setup.settings)},
                  {"metrics", flight_metrics(out.metrics)},
                  {"limits",
                   {{"thrust_low_m_s2", d.thrust_low},
                    {"thrust_high_m_s2", d.thrust_high},
                    {"tilt_max_rad", s.controller.translational.tilt_max},
                    {"jerk_max_m_s3", d.jerk_max},
                    {"body_rate_max_rad_s", s.airframe.body_rate_max},
                    {"rotor_thrust_max_n", s.airframe.thrust_max},
                    {"mass_kg", s.airframe.mass}}},
                  {"trace", "trace.csv"},
                  {"expectations_met", out.unmet.empty()},
                  {"unmet_expectations", out.unmet}};
  if (!s.variant.empty()) {
    summary["name"] = s.name + "/" + s.variant;
    summary["variant"] = {{"name", s.variant}, {"description", s.variant_description}};
  }
  if (setup.plan) {
    summary["plan"] = {{"duration_s", setup.plan->trajectory.total_duration()},
                       {"scale_factor", setup.plan->scale_factor}};
  }
  if (setup.source) {
    summary["replanning"] = {{"replans", setup.source->replans()},
                             {"fallbacks", setup.source->fallbacks()},
                             {"unflyable", setup.source->unflyable()}};
  }
  out.summary_json = summary.dump(2) + "\n";
  return out;
}

void write_flight(const std::filesystem::path& dir, const FlightRunResult& result) {
  write_directory_atomic(dir, [&](const std::filesystem::path& tmp) {
    write_text_atomic(tmp / "trace.csv", result.trace_csv);
    write_text_atomic(tmp / "summary.json", result.summary_json);
  });
}

bool FlightRuns::ok() const {
  for (const FlightRunResult& r : runs) {
    if (!r.unmet.empty()) return false;
  }
  return true;
}

FlightRuns run_flight_file(const FlightScenario& s) {
  FlightRuns out;
  if (s.variants.empty()) {
    out.runs.push_back(run_flight(s));
    return out;
  }
  FlightStacks stacks;  // variants with the same controller fly one stack (Γ once)
  check_flight(s);
  for (const FlightScenario& v : s.variants) {
    out.runs.push_back(detail_in_variant(v.variant, [&] { return run_flight(v, &stacks); }));
  }
  return out;
}

namespace {

// DIR/summary.json (kind flight_comparison) and DIR/<variant>/ of each flight, into tmp.
void write_flight_comparison(const std::filesystem::path& tmp, const FlightScenario& s,
                             const FlightRuns& runs) {
  json j = {{"kind", "flight_comparison"},
            {"name", s.name},
            {"description", s.description},
            {"file", s.file},
            {"runs", json::array()}};
  for (std::size_t i = 0; i < runs.runs.size(); ++i) {
    const FlightScenario& v = s.variants[i];
    const FlightRunResult& r = runs.runs[i];
    write_flight(tmp / v.variant, r);
    const json run = json::parse(r.summary_json);
    j["runs"].push_back({{"name", v.variant},
                         {"description", v.variant_description},
                         {"dir", v.variant},
                         {"trace", v.variant + "/trace.csv"},
                         {"controller", run["scenario"]["controller"]["kind"]},
                         {"metrics", run["metrics"]},
                         {"limits", run["limits"]},
                         {"expectations_met", r.unmet.empty()},
                         {"unmet_expectations", r.unmet}});
  }
  j["expectations_met"] = runs.ok();
  write_text_atomic(tmp / "summary.json", j.dump(2) + "\n");
}

}  // namespace

void write_flight_runs(const std::filesystem::path& dir, const FlightScenario& s,
                       const FlightRuns& runs) {
  if (s.variants.empty()) {
    write_flight(dir, runs.runs.front());
    return;
  }
  // The comparison and every flight's folder are replaced as a whole.
  write_directory_atomic(
      dir, [&](const std::filesystem::path& tmp) { write_flight_comparison(tmp, s, runs); });
}

std::string flight_runs_lines(const FlightScenario& s, const FlightRuns& runs) {
  std::ostringstream os;
  for (std::size_t i = 0; i < runs.runs.size(); ++i) {
    const sim::FlightMetrics& m = runs.runs[i].metrics;
    os << s.name << (s.variants.empty() ? "" : "/" + s.variants[i].variant) << ": " << m.samples
       << " samples, rms position error " << m.rms_position_error << " m, max "
       << m.max_position_error << " m, " << m.failed_steps << " failed steps, saturated "
       << m.saturated_time << " s\n";
    for (const std::string& u : runs.runs[i].unmet) os << "  NOT as expected: " << u << "\n";
  }
  return os.str();
}

std::string describe(const FlightScenario& s) {
  std::ostringstream os;
  const FlightPlannerSpec& p = s.planner;
  const sim::FlightControllerSettings& c = s.controller;
  os << "flight       " << s.name << (s.description.empty() ? "" : ": " + s.description) << "\n";
  os << "vehicle      " << s.preset << " (" << s.airframe.mass << " kg), mass x"
     << s.flight.mass_scale << ", inertia x" << s.flight.inertia_scale << ", thrust x"
     << s.flight.thrust_scale << "\n";
  os << "wind         mean " << s.flight.vehicle.wind.mean.transpose() << " m/s, gusts "
     << s.flight.vehicle.wind.gust_stddev.transpose() << " m/s\n";
  os << "planner      " << to_string(p.kind);
  if (p.kind != Kind::Hover && p.kind != Kind::Replanning) {
    os << " (minimum snap, aggressiveness " << p.minimum_snap.aggressiveness << ")";
  }
  os << "\ncontroller   " << sim::to_string(c.kind);
  if (c.kind != sim::FlightControllerKind::Pid) {
    os << ", N = " << c.horizon << ", disturbance model " << (c.disturbance_model ? "on" : "off")
       << ", preview " << (c.preview ? "on" : "off");
  }
  os << ", T_s = " << c.translational.sample_time << " s\n";
  os << "duration     "
     << (s.has_duration ? std::to_string(s.flight.duration) + " s" : "plan duration + 2 s") << "\n";
  return os.str();
}

}  // namespace trackmpc::io
