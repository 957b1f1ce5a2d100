// Flight scenarios (kind: flight): parsing with located errors, the one set-up shared by check
// and run (SetUpError at the key), PID flights end to end, one MPC flight.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "io/io_test_files.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io.hpp"

using namespace trackmpc;
namespace fs = std::filesystem;

namespace {

using test::replace;

// A short PID hover (no MPC set-up: milliseconds).
const char* const kPid = R"(kind: flight
name: pid_hover
vehicle:
  preset: quadrotor_1kg
  mass_scale: 1.1
  wind: {mean: [2, 0, 0], gust_stddev: 0.2, seed: 4}
  noise: {position_noise: 0.01, velocity_noise: 0.02, seed: 5}
planner:
  kind: hover
  position: [0, 0, 1]
controller:
  kind: pid
  translational: {tilt_max: 0.5}
  pid: {position_gain: 1.0, feed_forward: true}
duration: 2
)";

std::pair<int, int> where(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  const auto line_start = text.rfind('\n', pos);
  const int column = static_cast<int>(pos - (line_start == std::string::npos ? 0 : line_start + 1));
  int line = 1;
  for (std::size_t i = 0; i < pos; ++i) line += text[i] == '\n';
  return {line, column + 1};
}

// The file does not read: a ParseError at `at` naming `key` and `words`.
void expect_parse_error(const std::string& text, const std::string& at, const std::string& key,
                        const std::string& words) {
  SCOPED_TRACE(text);
  const auto [line, column] = where(text, at);
  try {
    io::parse_flight_scenario(text, "bad.yaml");
    ADD_FAILURE() << "parse_flight_scenario accepted the file";
  } catch (const io::SetUpError& e) {
    ADD_FAILURE() << "a set-up error while parsing: " << e.what();
  } catch (const ParseError& e) {
    const std::string prefix =
        "bad.yaml:" + std::to_string(line) + ":" + std::to_string(column) + ": " + key + ": ";
    EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

// The file reads; check_flight and run_flight reject it with the same SetUpError at `at`.
void expect_setup_error(const std::string& text, const std::string& at, const std::string& key,
                        const std::string& words) {
  SCOPED_TRACE(text);
  const io::FlightScenario s = io::parse_flight_scenario(text, "bad.yaml");
  const auto [line, column] = where(text, at);
  std::string check_what;
  try {
    io::check_flight(s);
    ADD_FAILURE() << "check_flight accepted the file";
  } catch (const io::SetUpError& e) {
    check_what = e.what();
    EXPECT_EQ(e.key(), key) << e.what();
    const std::string prefix =
        "bad.yaml:" + std::to_string(line) + ":" + std::to_string(column) + ": " + key + ": ";
    EXPECT_EQ(check_what.rfind(prefix, 0), 0u) << check_what;
    EXPECT_NE(check_what.find(words), std::string::npos) << check_what;
  }
  try {
    io::run_flight(s);
    ADD_FAILURE() << "run_flight accepted the file";
  } catch (const io::SetUpError& e) {
    EXPECT_EQ(std::string(e.what()), check_what);
  }
}

void expect_finite(const nlohmann::json& metrics) {
  for (auto it = metrics.begin(); it != metrics.end(); ++it) {
    EXPECT_TRUE(it.value().is_number()) << it.key();
    EXPECT_TRUE(std::isfinite(it.value().get<double>())) << it.key();
  }
}

fs::path example(const char* name) {
  return fs::path(TRACKMPC_SOURCE_DIR) / "examples" / name;
}

}  // namespace

TEST(Flight, FilesAreToldApart) {
  EXPECT_TRUE(io::is_flight_file(example("quadrotor_figure_eight.yaml")));
  EXPECT_TRUE(io::is_flight_file(example("quadrotor_hover_wind.yaml")));
  EXPECT_FALSE(io::is_plan_file(example("quadrotor_figure_eight.yaml")));
  EXPECT_FALSE(io::is_flight_file(example("plan_waypoints.yaml")));
  EXPECT_FALSE(io::is_flight_file(example("fig2_mpc_for_tracking.yaml")));
}

TEST(Flight, ValuesAndDefaults) {
  const io::FlightScenario s = io::parse_flight_scenario(kPid, "pid.yaml");
  EXPECT_EQ(s.name, "pid_hover");
  EXPECT_EQ(s.controller.kind, sim::FlightControllerKind::Pid);
  EXPECT_DOUBLE_EQ(s.flight.mass_scale, 1.1);
  EXPECT_DOUBLE_EQ(s.flight.vehicle.wind.mean.x(), 2.0);
  EXPECT_DOUBLE_EQ(s.flight.vehicle.wind.gust_stddev.z(), 0.2);
  EXPECT_EQ(s.flight.vehicle.wind.seed, 4u);
  EXPECT_DOUBLE_EQ(s.flight.vehicle.velocity_noise_stddev.y(), 0.02);
  EXPECT_DOUBLE_EQ(s.controller.translational.tilt_max, 0.5);
  EXPECT_DOUBLE_EQ(s.controller.pid.position_gain.y(), 1.0);
  EXPECT_TRUE(s.has_duration);
  EXPECT_FALSE(s.has_start);
  EXPECT_GT(s.locate("controller.pid.position_gain").line, 0);
  EXPECT_NE(io::describe(s).find("pid"), std::string::npos);
  // The example with every default: the plan's duration + 2 s, the MPC for tracking.
  const io::FlightScenario e = io::load_flight_scenario(example("quadrotor_hover_wind.yaml"));
  EXPECT_EQ(e.name, "quadrotor_hover_wind");
  EXPECT_EQ(e.controller.kind, sim::FlightControllerKind::MpcForTracking);
  EXPECT_EQ(e.planner.kind, io::FlightPlannerSpec::Kind::Hover);
}

TEST(Flight, ParseErrorsAtTheKey) {
  const std::string b = kPid;
  expect_parse_error(replace(b, "duration: 2", "duration: 2\nspeed: 3"), "speed", "speed",
                     "unknown key (expected one of: kind, name,");
  expect_parse_error(replace(b, "kind: flight", "kind: flyby"), "flyby", "kind",
                     "expected one of flight, got 'flyby'");
  expect_parse_error(replace(b, "preset: quadrotor_1kg", "preset: pelican"), "pelican",
                     "vehicle.preset", "expected one of quadrotor_1kg, crazyflie2");
  expect_parse_error(replace(b, "mass_scale: 1.1", "mass_scale: -1"), "-1", "vehicle.mass_scale",
                     "expected a positive number");
  expect_parse_error(replace(b, "mean: [2, 0, 0]", "mean: [2, 0]"), "[2, 0]", "vehicle.wind.mean",
                     "3");
  expect_parse_error(replace(b, "gust_stddev: 0.2", "gust_stddev: -0.2"), "-0.2",
                     "vehicle.wind.gust_stddev", "expected numbers >= 0");
  expect_parse_error(replace(b, "seed: 5", "seed: -5"), "-5", "vehicle.noise.seed",
                     "expected an integer >= 0");
  expect_parse_error(replace(b, "kind: hover", "kind: orbit"), "orbit", "planner.kind",
                     "expected one of figure_eight, race_course, waypoints, hover, replanning");
  expect_parse_error(replace(b, "position: [0, 0, 1]", "position: [0, 0, 1]\n  a: 2"), "a: 2",
                     "planner.a", "not a key of a 'hover' planner");
  expect_parse_error(replace(b, "kind: pid", "kind: lqr"), "lqr", "controller.kind",
                     "expected one of mpc_for_tracking, tracking_mpc, pid, got 'lqr'");
  expect_parse_error(replace(b, "kind: pid", "kind: pid\n  horizon: 10"), "horizon",
                     "controller.horizon", "not a key of a 'pid' controller");
  expect_parse_error(replace(b, "kind: pid", "kind: mpc_for_tracking"), "pid:", "controller.pid",
                     "not a key of a 'mpc_for_tracking' controller");
  expect_parse_error(replace(b,
                             "  kind: pid\n  translational: {tilt_max: 0.5}\n  pid: "
                             "{position_gain: 1.0, feed_forward: true}",
                             "  kind: tracking_mpc\n  offset_weight: 10"),
                     "offset_weight", "controller.offset_weight",
                     "not a key of a 'tracking_mpc' controller");
  expect_parse_error(replace(b, "tilt_max: 0.5", "tilt_max: high"), "high",
                     "controller.translational.tilt_max", "expected a number");
  expect_parse_error(replace(b, "feed_forward: true", "feed_forward: 2"), "2}",
                     "controller.pid.feed_forward", "");
  expect_parse_error(replace(b, "duration: 2\n", ""), "kind: flight", "duration",
                     "missing key 'duration' (a 'hover' planner has no plan duration");
  expect_parse_error(replace(b, "  kind: hover\n  position: [0, 0, 1]",
                             "  kind: waypoints\n  points: [[0, 0, 1]]"),
                     "[[0, 0, 1]]", "planner.points", "expected at least 2 waypoints");
  expect_parse_error(
      replace(b, "  kind: hover\n  position: [0, 0, 1]", "  kind: figure_eight\n  points: 3"),
      "3\ncontroller", "planner.points", "expected an integer >= 4");
  expect_parse_error(
      replace(b, "  kind: hover\n  position: [0, 0, 1]", "  kind: replanning\n  goal: {square: 1}"),
      "square", "planner.goal.square", "unknown key (expected one of: circle)");
}

// The MPCs' terminal ingredients (docs/flight.md "Terminal ingredients"), parsed only (no set-up).
TEST(Flight, TerminalKeysAreReadAndCheckedAtTheKey) {
  const std::string mpc =
      replace(kPid,
              "  kind: pid\n  translational: {tilt_max: 0.5}\n  pid: {position_gain: 1.0, "
              "feed_forward: true}",
              "  kind: mpc_for_tracking\n  terminal: equality\n  lambda: 0.6\n"
              "  terminal_state_weight: [100, 10, 1]\n  terminal_input_weight: 0.02");
  const io::FlightScenario s = io::parse_flight_scenario(mpc, "mpc.yaml");
  EXPECT_EQ(s.controller.terminal, mpc::TerminalKind::Equality);
  EXPECT_DOUBLE_EQ(s.controller.lambda, 0.6);
  EXPECT_DOUBLE_EQ(s.controller.terminal_state_weight.y(), 10.0);
  EXPECT_DOUBLE_EQ(s.controller.terminal_input_weight, 0.02);
  EXPECT_EQ(s.controller.qp_coordinates, mpc::QpCoordinates::Auto);
  EXPECT_EQ(
      io::parse_flight_scenario(replace(mpc, "lambda: 0.6", "qp_coordinates: inputs"), "c.yaml")
          .controller.qp_coordinates,
      mpc::QpCoordinates::Inputs);
  expect_parse_error(replace(mpc, "lambda: 0.6", "qp_coordinates: states"), "states",
                     "controller.qp_coordinates", "expected one of auto, inputs, terminal_state");
  expect_parse_error(replace(replace(mpc, "lambda: 0.6", "qp_coordinates: inputs"),
                             "kind: mpc_for_tracking", "kind: tracking_mpc"),
                     "qp_coordinates", "controller.qp_coordinates",
                     "not a key of a 'tracking_mpc' controller");
  const io::FlightScenario d = io::parse_flight_scenario(kPid, "pid.yaml");
  EXPECT_EQ(d.controller.terminal, mpc::TerminalKind::InvariantSet);
  EXPECT_TRUE(d.controller.terminal_state_weight.isZero(0.0));  // the stage weights
  expect_parse_error(replace(mpc, "terminal: equality", "terminal: none"), "none",
                     "controller.terminal", "expected one of invariant_set, equality");
  expect_parse_error(replace(mpc, "lambda: 0.6", "lambda: 1.5"), "1.5", "controller.lambda",
                     "expected a number in (0, 1)");
  expect_parse_error(replace(mpc, "  terminal_input_weight: 0.02", ""), "[100, 10, 1]",
                     "controller.terminal_state_weight",
                     "expected both terminal_state_weight and terminal_input_weight");
  expect_parse_error(replace(mpc, "[100, 10, 1]", "[100, 0, 1]"), "[100, 0, 1]",
                     "controller.terminal_state_weight", "expected positive numbers");
  expect_parse_error(replace(kPid, "kind: pid", "kind: pid\n  lambda: 0.5"), "lambda",
                     "controller.lambda", "not a key of a 'pid' controller");
}

TEST(Flight, SetUpErrorsAtTheKeyInCheckAndRun) {
  const std::string b = kPid;
  // The airframe's tilt limit is 45 degrees.
  expect_setup_error(replace(b, "tilt_max: 0.5", "tilt_max: 1.0"), "1.0",
                     "controller.translational.tilt_max",
                     "expected at most the airframe's tilt_max");
  expect_setup_error(replace(b, "{tilt_max: 0.5}", "{tilt_max: 0.5, thrust_fraction: 1.5}"), "1.5",
                     "controller.translational.thrust_fraction", "");
  expect_setup_error(replace(b, "duration: 2", "duration: 0.001"), "0.001", "duration",
                     "expected a finite duration of at least one outer sample");
}

TEST(Flight, PidRunsEndToEndAndWritesTheFiles) {
  const io::FlightScenario s = io::load_flight_scenario(example("quadrotor_figure_eight.yaml"));
  EXPECT_FALSE(s.has_duration);
  const io::FlightRunResult r = io::run_flight(s);
  EXPECT_EQ(r.metrics.failed_steps, 0);
  EXPECT_LT(r.metrics.rms_position_error, 0.5);
  const fs::path dir = fs::temp_directory_path() / "trackmpc_test_flight";
  fs::remove_all(dir);
  io::write_flight(dir, r);
  std::ifstream jf(dir / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(jf);
  EXPECT_EQ(j["kind"], "flight");
  EXPECT_EQ(j["trace"], "trace.csv");
  expect_finite(j["metrics"]);
  EXPECT_EQ(j["scenario"]["planner"]["kind"], "figure_eight");
  EXPECT_EQ(j["scenario"]["controller"]["kind"], "pid");
  const double plan = j["plan"]["duration_s"];
  EXPECT_NEAR(j["scenario"]["duration"].get<double>(), plan + 2.0, 1e-12);
  std::ifstream tf(dir / "trace.csv");
  std::string line;
  std::getline(tf, line);
  EXPECT_EQ(line.rfind("t,x,y,z,x_ref,y_ref,z_ref,error,d_hat_x", 0), 0u) << line;
  Index rows = 0;
  while (std::getline(tf, line)) ++rows;
  EXPECT_EQ(rows, j["metrics"]["samples"].get<Index>());
  Index files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 2);  // no temporary files left
  fs::remove_all(dir);
}

TEST(Flight, EveryPlannerFliesWithThePid) {
  const std::string b = kPid;
  for (const char* planner :
       {"  kind: race_course\n  start: [0, 0, 1]\n  aggressiveness: 1.2",
        "  kind: waypoints\n  points: [[0, 0, 1], [2, 0, 1.5], [2, 2, 1.5]]",
        "  kind: replanning\n  goal: {circle: {centre: [0, 0, 1.5], radius: 2, rate: 0.3}}\n"
        "  max_duration: 3"}) {
    SCOPED_TRACE(planner);
    const std::string text = replace(b, "  kind: hover\n  position: [0, 0, 1]", planner);
    const io::FlightScenario s = io::parse_flight_scenario(text, "p.yaml");
    const io::FlightRunResult r = io::run_flight(s);
    EXPECT_GT(r.metrics.samples, 50);
    EXPECT_EQ(r.metrics.failed_steps, 0);
    EXPECT_TRUE(std::isfinite(r.metrics.rms_position_error));
    expect_finite(nlohmann::json::parse(r.summary_json)["metrics"]);
  }
}

// One MPC flight (Γ by Gilbert–Tan: the slow part): hover in wind, offset-free.
TEST(Flight, MpcHoverInWind) {
  const io::FlightScenario s = io::load_flight_scenario(example("quadrotor_hover_wind.yaml"));
  const io::FlightRunResult r = io::run_flight(s);
  EXPECT_EQ(r.metrics.failed_steps, 0);
  EXPECT_LT(r.metrics.final_position_error, 0.05);
  EXPECT_LT(r.metrics.rms_disturbance_error, 1.0);
  const nlohmann::json j = nlohmann::json::parse(r.summary_json);
  expect_finite(j["metrics"]);
  EXPECT_EQ(j["scenario"]["controller"]["disturbance_model"], true);
}

// `variants:` of a flight file: each a flight with the file's sections completed; those with the
// same controller fly one stack; `expect:` decides run's verdict; the errors name the variant.
TEST(Flight, VariantsShareTheirStackAndMeetTheirExpectations) {
  const std::string text = std::string(kPid) +
                           "variants:\n"
                           "  - name: calm\n"
                           "    vehicle: {wind: {mean: [0, 0, 0]}}\n"
                           "  - name: gusty\n"
                           "    vehicle: {wind: {gust_stddev: 0.5}}\n"
                           "  - name: stiffer\n"
                           "    controller: {pid: {position_gain: 2.0}}\n"
                           "    expect: {failed_steps: {max: 0}}\n";
  const io::FlightScenario s = io::parse_flight_scenario(text, "v.yaml");
  ASSERT_EQ(s.variants.size(), 3u);
  EXPECT_EQ(s.variants[0].variant, "calm");
  EXPECT_EQ(s.variants[0].name, "pid_hover");
  EXPECT_TRUE(s.variants[0].flight.vehicle.wind.mean.isZero());
  EXPECT_DOUBLE_EQ(s.variants[1].flight.vehicle.wind.mean.x(), 2.0);  // the file's
  EXPECT_DOUBLE_EQ(s.variants[1].flight.vehicle.wind.gust_stddev.x(), 0.5);
  EXPECT_DOUBLE_EQ(s.variants[1].flight.mass_scale, 1.1);
  EXPECT_DOUBLE_EQ(s.variants[2].controller.pid.position_gain.x(), 2.0);
  EXPECT_DOUBLE_EQ(s.variants[2].controller.translational.tilt_max, 0.5);  // the file's
  io::FlightStacks stacks;
  for (const io::FlightScenario& v : s.variants) (void)io::set_up_flight(v, &stacks);
  EXPECT_EQ(stacks.size(), 2u);  // calm and gusty fly one controller, stiffer its own
  const io::FlightRuns runs = io::run_flight_file(s);
  ASSERT_EQ(runs.runs.size(), 3u);
  EXPECT_TRUE(runs.ok());
  // The calm hover is the one without wind: the smallest error.
  EXPECT_LT(runs.runs[0].metrics.rms_position_error, runs.runs[1].metrics.rms_position_error);
  const fs::path dir = fs::temp_directory_path() / "trackmpc_test_flight_variants";
  fs::remove_all(dir);
  io::write_flight_runs(dir, s, runs);
  std::ifstream f(dir / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j["kind"], "flight_comparison");
  ASSERT_EQ(j["runs"].size(), 3u);
  EXPECT_EQ(j["runs"][2]["controller"], "pid");
  for (const char* name : {"calm", "gusty", "stiffer"}) {
    EXPECT_TRUE(fs::exists(dir / name / "trace.csv")) << name;
    std::ifstream g(dir / name / "summary.json");
    EXPECT_EQ(nlohmann::json::parse(g)["name"], std::string("pid_hover/") + name);
  }
  fs::remove_all(dir);
  EXPECT_NE(io::flight_runs_lines(s, runs).find("pid_hover/gusty: "), std::string::npos);
}

TEST(Flight, VariantAndExpectErrorsAtTheKey) {
  auto expect_at = [](const std::string& text, const std::string& needle,
                      const std::string& words) {
    const auto pos = text.rfind(needle);
    ASSERT_NE(pos, std::string::npos) << needle;
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
    try {
      io::parse_flight_scenario(text, "v.yaml");
      FAIL() << "no ParseError for " << needle;
    } catch (const ParseError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  const std::string v = std::string(kPid) + "variants:\n  - name: a\n";
  expect_at(v + "    kind: flight\n", "kind: flight\n", "variants[0].kind: unknown key");
  expect_at(v + "    planner: {kind: hover, radius: 2}\n", "radius", "(in variant 'a')");
  expect_at(v + "    duration: -1\n", "-1", "(in variant 'a')");
  expect_at(std::string(kPid) + "expect: {failed: {max: 0}}\n", "failed:", "expect.failed");
  expect_at(std::string(kPid) + "expect: {failed_steps: {max: x}}\n", "x}",
            "expect.failed_steps.max");
  expect_at(std::string(kPid) + "expect: {failed_steps: {min: 3, max: 1}}\n", "{min: 3",
            "expected min <= max");
  // A failed expectation makes the flight fail (run exits 1).
  const io::FlightScenario strict =
      io::parse_flight_scenario(std::string(kPid) + "expect: {failed_steps: {min: 1}}\n", "s.yaml");
  const io::FlightRuns runs = io::run_flight_file(strict);
  EXPECT_FALSE(runs.ok());
  ASSERT_EQ(runs.runs[0].unmet.size(), 1u);
  EXPECT_EQ(runs.runs[0].unmet[0], "failed_steps = 0, expected at least 1");
}

// The quadrotor demo's file: its variants as the library reads them (no set-up here: the MPC
// stacks take 10-25 s each; the demo and `trackmpc check` in test_cli.py set them up).
TEST(Flight, QuadrotorFlightsFile) {
  const io::FlightScenario s =
      io::load_flight_scenario(fs::path(TRACKMPC_SOURCE_DIR) / "examples/quadrotor_flights.yaml");
  ASSERT_EQ(s.variants.size(), 10u);
  std::map<std::string, const io::FlightScenario*> by;
  for (const auto& v : s.variants) by[v.variant] = &v;
  EXPECT_EQ(by.at("hover_wind")->planner.kind, io::FlightPlannerSpec::Kind::Hover);
  EXPECT_DOUBLE_EQ(by.at("hover_wind")->flight.duration, 15.0);
  EXPECT_FALSE(by.at("hover_wind_no_disturbance_model")->controller.disturbance_model);
  EXPECT_EQ(by.at("eight_pid")->controller.kind, sim::FlightControllerKind::Pid);
  EXPECT_DOUBLE_EQ(by.at("eight_heavy_mpc")->flight.mass_scale, 1.2);
  EXPECT_EQ(by.at("eight_aggressive_tracking_mpc")->controller.kind,
            sim::FlightControllerKind::TrackingMpc);
  EXPECT_DOUBLE_EQ(by.at("eight_aggressive_tracking_mpc")->planner.minimum_snap.aggressiveness,
                   2.0);
  EXPECT_EQ(by.at("eight_aggressive_tracking_mpc")->expect_failed_steps.min, 1.0);
  EXPECT_EQ(by.at("replanning")->planner.kind, io::FlightPlannerSpec::Kind::Replanning);
  EXPECT_DOUBLE_EQ(by.at("replanning")->planner.replanner.max_duration, 4.0);
}
