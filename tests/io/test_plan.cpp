// Plan files: parsing (located errors) and the generated plans.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "trackmpc/core/error.hpp"
#include "trackmpc/io.hpp"

namespace fs = std::filesystem;
using namespace trackmpc;

namespace {

void expect_error(const std::string& text, int line, int column, const std::string& words) {
  try {
    io::parse_plan(text, "p.yaml");
    FAIL() << "no ParseError for:\n" << text;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.column(), column) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

// theory.md F.1 small hand case: p0 = 0, v0 = 1, a0 = 0, T = 2, final v = 0 and a = 0, p
// free: α = 0, β = 1.5, γ = −1.5, p(T) = 1, J = 0.75 (per axis; here on x only).
const char* kHand = R"(kind: primitive
vehicle: {f_min: 1, f_max: 30, omega_max: 20}
primitive:
  start: {position: [0, 0, 1], velocity: [1, 0, 0]}
  end: {velocity: [0, 0, 0], acceleration: [0, 0, 0]}
  duration: 2
)";

}  // namespace

TEST(Plan, EveryPlanExampleLoadsAndRuns) {
  int plans = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(TRACKMPC_SOURCE_DIR) / "examples")) {
    if (entry.path().extension() != ".yaml") continue;
    const bool is_plan = io::is_plan_file(entry.path());
    EXPECT_EQ(is_plan, entry.path().stem().string().rfind("plan_", 0) == 0) << entry.path();
    if (!is_plan) continue;
    SCOPED_TRACE(entry.path().string());
    const io::PlanSpec p = io::load_plan(entry.path());
    const io::PlanResult r = io::run_plan(p);
    EXPECT_TRUE(r.feasible);
    EXPECT_GT(r.samples.rows(), 10);
    const nlohmann::json j = nlohmann::json::parse(r.summary_json);
    EXPECT_EQ(j["kind"], "plan");
    EXPECT_FALSE(io::describe(p).empty());
    ++plans;
  }
  EXPECT_GE(plans, 3);
}

TEST(Plan, PrimitiveHandCase) {
  const io::PlanSpec p = io::parse_plan(kHand);
  EXPECT_FALSE(p.end.has_position);
  const io::PlanResult r = io::run_plan(p);
  const nlohmann::json j = nlohmann::json::parse(r.summary_json);
  EXPECT_NEAR(j["alpha"][0].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(j["beta"][0].get<double>(), 1.5, 1e-12);
  EXPECT_NEAR(j["gamma"][0].get<double>(), -1.5, 1e-12);
  EXPECT_NEAR(j["cost"].get<double>(), 0.75, 1e-12);
  const Index last = r.samples.rows() - 1;
  EXPECT_NEAR(r.samples(last, 0), 2.0, 1e-12);
  EXPECT_NEAR(r.samples(last, 1), 1.0, 1e-12);  // p_x(T) = 1
  EXPECT_NEAR(r.samples(last, 4), 0.0, 1e-12);  // v_x(T) = 0
  // Thrust column is ‖a − g‖: hovering at the end, 9.81.
  EXPECT_NEAR(r.samples(last, 13), 9.81, 1e-9);
}

TEST(Plan, LoweredThrustLimitIsInfeasible) {
  const io::PlanSpec ok =
      io::load_plan(fs::path(TRACKMPC_SOURCE_DIR) / "examples/plan_primitive.yaml");
  io::PlanSpec p = ok;
  p.vehicle.f_max = 12.0;  // the published demo needs more (theory.md F.1)
  const io::PlanResult r = io::run_plan(p);
  EXPECT_FALSE(r.feasible);
  const nlohmann::json j = nlohmann::json::parse(r.summary_json);
  EXPECT_NE(j["input_feasibility"].get<std::string>(), "feasible");
}

TEST(Plan, WaypointsPassThroughPoints) {
  const io::PlanSpec p =
      io::load_plan(fs::path(TRACKMPC_SOURCE_DIR) / "examples/plan_waypoints.yaml");
  const io::PlanResult r = io::run_plan(p);
  // Samples at every segment boundary hit the waypoints (durations are multiples of dt).
  double t = 0.0;
  for (Index i = 0; i < p.points.rows(); ++i) {
    const Index k = static_cast<Index>(std::llround(t / p.sample_time));
    EXPECT_NEAR((r.samples.block<1, 3>(k, 1) - p.points.row(i)).norm(), 0.0, 1e-9) << i;
    if (i + 1 < p.points.rows()) t += p.durations(i);
  }
}

// Issue 16: a waypoint [1e300, 0, 1.5] was accepted and 400 of 401 rows of trajectory.csv were
// inf/NaN with rate_max = 0. Now an error at waypoints.points naming the waypoint (exit code 4
// in the CLI), before anything is written.
TEST(Plan, NonFiniteWaypointTrajectoryIsAnErrorNamingTheWaypoint) {
  std::ifstream f(fs::path(TRACKMPC_SOURCE_DIR) / "examples/plan_waypoints.yaml");
  std::stringstream text;
  text << f.rdbuf();
  std::string yaml = text.str();
  const std::string from = "- [2, 0, 1.5]";
  ASSERT_NE(yaml.find(from), std::string::npos);
  yaml.replace(yaml.find(from), from.size(), "- [1e300, 0, 1.5]");
  const io::PlanSpec p = io::parse_plan(yaml, "wp.yaml");
  try {
    const io::PlanResult r = io::run_plan(p);
    ADD_FAILURE() << "accepted; finite samples: " << r.samples.allFinite();
  } catch (const io::SetUpError& e) {
    EXPECT_EQ(e.key(), "waypoints.points");
    EXPECT_EQ(e.line(), p.locations.at("waypoints.points").line);
    const std::string what = e.what();
    EXPECT_NE(what.find("waypoint 1 = [1e+300, 0, 1.5]"), std::string::npos) << what;
    EXPECT_NE(what.find("not finite"), std::string::npos) << what;
  }
}

TEST(Plan, Errors) {
  expect_error(std::string(kHand) + "waypoints: {}\n", 7, 12, "not used by a 'primitive' plan");
  expect_error(std::string(kHand) + "speed: 1\n", 7, 1, "unknown key");
  expect_error("kind: primitive\nprimitive:\n  end: {}\n  duration: 1\n", 3, 8,
               "expected at least one of position");
  expect_error("kind: primitive\nprimitive:\n  end: {position: [1, 2]}\n  duration: 1\n", 3, 19,
               "expected a list of 3 numbers");
  expect_error("kind: waypoints\nwaypoints:\n  points: [[0, 0, 0], [1, 1, 1]]\n  durations: [0]\n",
               4, 14, "durations > 0");
  expect_error("kind: waypoints\nwaypoints:\n  points: [[0, 0, 0]]\n  durations: []\n", 3, 11,
               "at least 2 waypoints");
  expect_error("kind: orbit\n", 1, 7, "expected one of primitive, waypoints, replanning");
  expect_error(
      "kind: primitive\nvehicle: {f_min: 10, f_max: 5}\nprimitive:\n  end: {position: [1, "
      "0, 0]}\n  duration: 1\n",
      2, 29, "f_min");  // at vehicle.f_max, which must exceed f_min
  expect_error("kind: replanning\nreplanning:\n  goal: {kind: point}\n  duration: 1\n", 3, 9,
               "missing key 'position'");
}

namespace {

std::string replanning_example_with(const std::string& from, const std::string& to) {
  std::ifstream f(fs::path(TRACKMPC_SOURCE_DIR) / "examples" / "plan_replanning.yaml");
  std::ostringstream os;
  os << f.rdbuf();
  std::string text = os.str();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

}  // namespace

// duration: 1.0e-12 gave zero calls and a read of an empty vector (SIGSEGV). A plan file now
// refuses a duration below one sample_time at the key (tests/bad_input); a PlanSpec built in
// code with one still flies one period.
TEST(Plan, ReplanningTinyDurationFliesOnePeriod) {
  EXPECT_THROW((void)io::parse_plan(replanning_example_with("duration: 4\n", "duration: 1.0e-12\n"),
                                    "p.yaml"),
               ParseError);
  io::PlanSpec p =
      io::parse_plan(replanning_example_with("duration: 4\n", "duration: 1\n"), "p.yaml");
  p.duration = 1.0e-12;
  const io::PlanResult r = io::run_plan(p);
  const nlohmann::json j = nlohmann::json::parse(r.summary_json);
  EXPECT_EQ(j["calls"], 1);
  EXPECT_EQ(j["call_log"].size(), 1u);
  EXPECT_EQ(r.samples.rows(), 6);  // period 0.1 s / sample_time 0.02 s, and the final state
  EXPECT_NEAR(r.samples(5, 0), 0.1, 1e-15);
  EXPECT_TRUE(r.samples.allFinite());
  EXPECT_TRUE(r.feasible);
}

// A goal inside an obstacle: no candidate is ever feasible. The run flies the replanner's
// emergency stop (from 1 m/s, to rest), never the cheapest candidate into the obstacle.
TEST(Plan, ReplanningFliesTheFallbackNotAnInfeasibleCandidate) {
  for (const char* policy : {"keep_last_feasible", "emergency_stop"}) {
    SCOPED_TRACE(policy);
    const std::string text = R"(kind: replanning
vehicle: {f_min: 5, f_max: 30, omega_max: 10, v_max: 5}
environment:
  floor: 0
  obstacles: [{lower: [1, -0.5, 0], upper: [2, 0.5, 2]}]
sample_time: 0.02
replanning:
  start: {position: [-1, 0, 1], velocity: [1, 0, 0], acceleration: [0, 0, 0]}
  goal: {kind: point, position: [1.5, 0, 1]}
  period: 0.1
  duration: 5
  fallback: )" + std::string(policy) +
                             "\n";
    const io::PlanSpec p = io::parse_plan(text, "p.yaml");
    const io::PlanResult r = io::run_plan(p);
    const nlohmann::json j = nlohmann::json::parse(r.summary_json);
    EXPECT_FALSE(r.feasible);
    EXPECT_EQ(j["failed_calls"], 50);
    EXPECT_EQ(j["fallback_emergency_stop"], 50);
    EXPECT_EQ(j["fallback_last_feasible"], 0);
    EXPECT_EQ(j["not_flyable_calls"], 0);
    EXPECT_EQ(j["call_log"][0]["fallback"], "emergency stop");
    EXPECT_TRUE(j["sampled"]["environment_ok"].get<bool>());
    EXPECT_LE(j["sampled"]["thrust_max"].get<double>(), 30.0);
    EXPECT_GE(j["sampled"]["thrust_min"].get<double>(), 5.0);
    EXPECT_LE(j["sampled"]["rate_max"].get<double>(), 10.0);
    EXPECT_LT(j["final_speed"].get<double>(), 1e-9);
    EXPECT_LT(j["final_position"][0].get<double>(), 1.0);  // stopped short of the obstacle
  }
  expect_error(
      "kind: replanning\nreplanning:\n  goal: {kind: stop}\n  duration: 1\n  fallback: hover\n", 5,
      13, "expected one of keep_last_feasible, emergency_stop");
  const io::PlanSpec p = io::parse_plan(
      "kind: replanning\nreplanning:\n  goal: {kind: stop}\n  duration: 1\n  fallback: "
      "emergency_stop\n");
  EXPECT_EQ(p.replanner.fallback, multicopter::ReplanFallback::EmergencyStop);
  EXPECT_EQ(io::parse_plan("kind: replanning\nreplanning:\n  goal: {kind: stop}\n  duration: 1\n")
                .replanner.fallback,
            multicopter::ReplanFallback::KeepLastFeasible);
}

// A plan's `name` is one folder name too (out/<name>): "../x" is an error at the key.
TEST(Plan, NameIsOneFolderName) {
  std::ifstream in(std::string(TRACKMPC_SOURCE_DIR) + "/examples/plan_primitive.yaml");
  std::stringstream buf;
  buf << in.rdbuf();
  std::string text = buf.str();
  const auto pos = text.find("name: plan_primitive");
  ASSERT_NE(pos, std::string::npos);
  EXPECT_EQ(io::parse_plan(text, "ok.yaml").name, "plan_primitive");
  text.replace(pos, std::string("name: plan_primitive").size(), "name: \"../../x\"");
  try {
    io::parse_plan(text, "bad.yaml");
    ADD_FAILURE() << "a name with '/' was accepted";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 4) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected a non-empty name"), std::string::npos);
  }
}

// waypoints.time_allocation and waypoints.scale_to_limits (the waypoints demo's
// examples/plan_courtyard.yaml): the allocation lowers energy + ρ·time, the scaling keeps the
// limits on the samples, the flown durations are the allocated ones times the factor.
TEST(Plan, WaypointsTimeAllocationAndScaling) {
  const io::PlanSpec p =
      io::load_plan(fs::path(TRACKMPC_SOURCE_DIR) / "examples/plan_courtyard.yaml");
  ASSERT_TRUE(p.time_weight.has_value());
  EXPECT_DOUBLE_EQ(*p.time_weight, 200.0);
  EXPECT_TRUE(p.scale_to_limits);
  // Default initial durations: the chord lengths (1 m/s), at least 0.5 s.
  ASSERT_EQ(p.durations.size(), 7);
  EXPECT_NEAR(p.durations(0), std::sqrt(9.0 + 1.0 + 0.25), 1e-12);
  const io::PlanResult r = io::run_plan(p);
  EXPECT_TRUE(r.feasible);
  const nlohmann::json j = nlohmann::json::parse(r.summary_json);
  EXPECT_EQ(j["allocation"]["status"], "optimal");
  EXPECT_LT(j["allocation"]["objective"].get<double>(),
            j["allocation"]["initial_objective"].get<double>());
  const double k = j["scaling"]["factor"];
  EXPECT_LT(k, 1.0);  // the allocation is slower than the limits allow: sped up
  EXPECT_TRUE(j["scaling"]["feasible"].get<bool>());
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_NEAR(j["durations"][i].get<double>(), k * j["allocation"]["durations"][i].get<double>(),
                1e-9);
  }
  EXPECT_LE(j["sampled"]["thrust_max"].get<double>(), p.vehicle.f_max * 1.001);
  EXPECT_LE(j["sampled"]["rate_max"].get<double>(), p.vehicle.omega_max * 1.001);
  // The last sample (within one sample time of the end, where the vehicle comes to rest) is
  // the last waypoint.
  const Index n = r.samples.rows() - 1;
  EXPECT_NEAR(r.samples(n, 0), j["duration"].get<double>(), p.sample_time);
  EXPECT_NEAR(r.samples(n, 1), 0.0, 1e-6);
  EXPECT_NEAR(r.samples(n, 3), 1.0, 1e-6);
}

TEST(Plan, WaypointsNewKeysErrors) {
  const std::string base =
      "kind: waypoints\nvehicle: {f_min: 1, f_max: 30, omega_max: 20}\nwaypoints:\n"
      "  points: [[0, 0, 1], [1, 0, 1]]\n";
  // Without a time allocation the durations are required.
  expect_error(base, 4, 3, "waypoints: missing key 'durations'");
  expect_error(base + "  time_allocation: {rho: 2}\n", 5, 21,
               "waypoints.time_allocation.rho: unknown key");
  expect_error(base + "  time_allocation: {time_weight: -1}\n", 5, 34,
               "waypoints.time_allocation.time_weight");
  expect_error(base + "  time_allocation: 3\n", 5, 20, "expected a map");
  expect_error(base + "  durations: [1]\n  scale_to_limits: maybe\n", 6, 20,
               "waypoints.scale_to_limits");
  const io::PlanSpec ok = io::parse_plan(base + "  time_allocation: {time_weight: 10}\n");
  EXPECT_DOUBLE_EQ(ok.durations(0), 1.0);  // the chord, 1 m
  EXPECT_FALSE(ok.scale_to_limits);
}

// replanning.goal kind lissajous, replanning.stop_at and test_all (the replanning demo's
// examples/plan_chase.yaml): every call feasible, the goal's motion followed, then at rest.
TEST(Plan, ReplanningLissajousGoalAndEmergencyStop) {
  const io::PlanSpec p = io::load_plan(fs::path(TRACKMPC_SOURCE_DIR) / "examples/plan_chase.yaml");
  ASSERT_TRUE(p.lissajous.has_value());
  EXPECT_DOUBLE_EQ(p.lissajous->rate.y(), 0.9);
  ASSERT_TRUE(p.stop_at.has_value());
  EXPECT_DOUBLE_EQ(*p.stop_at, 9.0);
  EXPECT_TRUE(p.replanner.test_all);
  const io::PlanResult r = io::run_plan(p);
  EXPECT_TRUE(r.feasible);
  const nlohmann::json j = nlohmann::json::parse(r.summary_json);
  EXPECT_EQ(j["calls"], 1200);
  EXPECT_EQ(j["candidates_tested_mean"].get<double>(), 15.0);  // test_all: every candidate
  EXPECT_LT(j["final_speed"].get<double>(), 1e-3);
  EXPECT_FALSE(j.contains("final_goal_distance"));  // the last goal is the stop
  // Before the stop the vehicle is still moving (it chases the goal).
  const Index k8 = static_cast<Index>(8.0 / p.sample_time);
  EXPECT_GT(r.samples.row(k8).segment(4, 3).norm(), 0.1);
  EXPECT_TRUE(j["sampled"]["environment_ok"].get<bool>());
}

TEST(Plan, ReplanningNewKeysErrors) {
  const std::string base =
      "kind: replanning\nvehicle: {f_min: 5, f_max: 30, omega_max: 10}\nreplanning:\n"
      "  start: {position: [0, 0, 1], velocity: [0, 0, 0], acceleration: [0, 0, 0]}\n"
      "  duration: 0.1\n";
  expect_error(base + "  goal: {kind: lissajous, centre: [0, 0, 1], amplitude: [1, 1, 0]}\n", 6, 9,
               "replanning.goal: missing key 'rate'");
  expect_error(base +
                   "  goal: {kind: lissajous, centre: [0, 0, 1], amplitude: [1, 1], "
                   "rate: [1, 1, 1]}\n",
               6, 57, "replanning.goal.amplitude");
  expect_error(base +
                   "  goal: {kind: lissajous, centre: [0, 0, 1], amplitude: [1, 1, 0], "
                   "rate: [1, 1, 1], speed: 2}\n",
               6, 85, "replanning.goal.speed: unknown key");
  expect_error(base + "  goal: {kind: stop}\n  stop_at: -1\n", 7, 12, "replanning.stop_at");
  expect_error(base + "  goal: {kind: stop}\n  test_all: sometimes\n", 7, 13,
               "replanning.test_all");
}
