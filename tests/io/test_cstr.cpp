// The nonlinear CSTR of Pannocchia & Rawlings (AIChE J. 2003) as a scenario file
// (examples/cstr_offset_free.yaml, the demo "offset_free"): plant.kind cstr, model.kind
// linearised_plant, controller.outputs and the estimator's selected disturbances. A 10 % step in
// the unmeasured inlet flow F0: with the paper's disturbance model (n_d = p = 3: output
// disturbances on c and h, an input disturbance on F) the controlled outputs return to their
// setpoints exactly; with output disturbances on c and h only (n_d = 2 < p) an offset remains.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "io/io_test_files.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/io.hpp"
#include "trackmpc/sim/plant.hpp"

namespace fs = std::filesystem;
using namespace trackmpc;
using test::replace;

namespace {

io::Scenario cstr_example() {
  return io::load_scenario(fs::path(TRACKMPC_SOURCE_DIR) / "examples" / "cstr_offset_free.yaml");
}

// A small CSTR file: the example's structure with round weights.
const char* const kCstr = R"(model:
  kind: linearised_plant
plant:
  kind: cstr
  disturbance: {inlet_flow: 0.1, start: 10}
constraints:
  x: {min: [-0.8, -300, -0.6], max: [7, 2900, 5]}
  u: {min: [-300, -0.1], max: [2700, 0.9]}
controller:
  kind: target
  outputs: [1, 3]
estimator:
  kind: offset_free
  disturbance: {outputs: [1, 3], inputs: [2]}
reference:
  kind: piecewise_constant
  steps:
    - {time: 0, value: [0, 0]}
duration: 20
)";

void expect_error_at(const std::string& text, int line, const std::string& key,
                     const std::string& words) {
  try {
    const io::Scenario s = io::parse_scenario(text, "bad.yaml");
    io::check_scenario(s);
    FAIL() << "no ParseError for:\n" << text;
  } catch (const ParseError& e) {
    test::expect_located(e, line, key, words);
  }
}

}  // namespace

TEST(Cstr, ExampleReadsTheLibrarysModel) {
  const io::Scenario s = cstr_example();
  ASSERT_TRUE(s.plant.cstr.has_value());
  EXPECT_TRUE(s.linearised_plant);
  const sim::CstrParameters p;  // the file keeps the library's parameters
  const sim::CstrSteadyState ss = sim::cstr_steady_state(p);
  EXPECT_TRUE(s.plant.cstr->steady.x == ss.x);
  const sim::CstrLinearisation lin = sim::cstr_linearise(p, ss, 1.0);
  EXPECT_TRUE(s.model.A() == lin.model.A());
  EXPECT_TRUE(s.model.B() == lin.model.B());
  EXPECT_DOUBLE_EQ(s.plant.cstr->inlet_flow_step, 0.1);
  EXPECT_EQ(s.controlled_outputs, (std::vector<Index>{0, 2}));
  EXPECT_EQ(s.controlled_size(), 2);
  // n_d = 3: D_d puts d1 on c and d2 on h; d3 enters like the outlet flow F (B_d = B[:,1]).
  const estimation::DisturbanceModel& dm = s.estimator.disturbance;
  ASSERT_EQ(dm.nd(), 3);
  EXPECT_TRUE(dm.Bd.col(2) == lin.model.B().col(1));
  EXPECT_EQ(dm.Bd.leftCols(2).norm(), 0.0);
  EXPECT_EQ(dm.Dd(0, 0), 1.0);
  EXPECT_EQ(dm.Dd(2, 1), 1.0);
  EXPECT_EQ(dm.Dd.col(2).norm(), 0.0);
  EXPECT_NO_THROW(estimation::check_detectable(s.model, dm));
  ASSERT_EQ(s.variants.size(), 2u);
  EXPECT_EQ(s.variants[1].estimator.disturbance.nd(), 2);
  EXPECT_EQ(s.variants[1].estimator.disturbance.Bd.norm(), 0.0);
}

TEST(Cstr, PaperDisturbanceModelRemovesTheOffsetTheOtherDoesNot) {
  const io::ScenarioRuns runs = io::run_scenario_file(cstr_example());
  ASSERT_EQ(runs.runs.size(), 2u);
  EXPECT_TRUE(runs.ok());
  const io::RunResult& with = runs.runs[0];
  const io::RunResult& without = runs.runs[1];
  for (const io::RunResult* r : {&with, &without}) {
    EXPECT_EQ(r->statistics.failed_steps, 0);
    EXPECT_EQ(r->statistics.max_constraint_violation, 0.0);
    ASSERT_EQ(r->statistics.final_tracking_errors.size(), 2);
    ASSERT_EQ(r->trace.size(), 61);
    EXPECT_EQ(r->trace.ny(), 3);  // y = (c, T, h) measured, (c, h) controlled
  }
  // The state at t = 60 min in deviation variables: c and h back at their setpoints.
  EXPECT_LT(with.statistics.final_tracking_errors(0), 1e-9);
  EXPECT_LT(with.statistics.final_tracking_errors(1), 1e-9);
  // The inlet flow really stepped: the input disturbance estimate d̂3 moved off zero.
  EXPECT_GT(std::abs(with.trace.d_hat(60, 2)), 1e-3);
  // Measured: about 2.4e-3 kmol/m³ in c and 0.107 m in h.
  EXPECT_GT(without.statistics.final_tracking_errors(0), 1e-4);
  EXPECT_GT(without.statistics.final_tracking_errors(1), 1e-2);
  // Before the disturbance both loops sit at the steady state.
  EXPECT_LT(with.trace.y.row(9).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Cstr, SmallFileRunsAndChecks) {
  const io::Scenario s = io::parse_scenario(kCstr, "cstr.yaml");
  EXPECT_NO_THROW(io::check_scenario(s));
  EXPECT_NE(io::describe(s).find("nonlinear CSTR"), std::string::npos);
  const io::RunResult r = io::run_scenario(s);
  EXPECT_EQ(r.statistics.failed_steps, 0);
}

// parameters.F0 sets the operating point too (it used to be ignored there: the plant ran at
// the file's F0 while the model and the deviations were those of F0 = 0.1).
TEST(Cstr, InletFlowOfTheFileIsTheOperatingPoint) {
  const std::string text = replace(
      replace(kCstr, "  disturbance: {inlet_flow: 0.1, start: 10}\n", "  parameters: {F0: 0.12}\n"),
      "duration: 20\n", "duration: 10\n");
  const io::Scenario s = io::parse_scenario(text, "cstr.yaml");
  ASSERT_TRUE(s.plant.cstr.has_value());
  EXPECT_EQ(s.plant.cstr->steady.F0, 0.12);
  sim::CstrParameters p;
  p.F0 = 0.12;
  EXPECT_TRUE(s.model.A() == sim::cstr_linearise(p, sim::cstr_steady_state(p), 1.0).model.A());
  // No disturbance: the loop starts at its steady state and stays there (deviations ~0).
  const io::RunResult r = io::run_scenario(s);
  EXPECT_EQ(r.statistics.failed_steps, 0);
  EXPECT_LT(r.trace.y.cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Cstr, BadValuesAreRejectedAtTheirLine) {
  const std::string base = kCstr;
  // A linearised_plant model needs a nonlinear plant.
  expect_error_at(replace(base, "  kind: cstr\n", "  kind: linear\n"), 2, "model.kind",
                  "plant.kind: cstr");
  expect_error_at(replace(base, "  kind: cstr\n", "  kind: banana\n"), 4, "plant.kind",
                  "linear, cstr");
  expect_error_at(replace(base, "  kind: cstr\n", "  kind: cstr\n  parameters: {r: -1}\n"), 5,
                  "plant.parameters.r", "positive");
  expect_error_at(replace(base, "  kind: cstr\n", "  kind: cstr\n  parameters: {F00: 1}\n"), 5,
                  "plant.parameters.F00", "");
  expect_error_at(replace(base, "inlet_flow: 0.1", "inlet_flow: -2"), 5,
                  "plant.disturbance.inlet_flow", "greater than -1");
  expect_error_at(replace(base, "{inlet_flow: 0.1, start: 10}", "{input: [1, 1], start: 10}"), 5,
                  "plant.disturbance.input", "");
  expect_error_at(replace(base, "  kind: cstr\n", "  kind: cstr\n  model: {A: 1, B: 1}\n"), 5,
                  "plant.model", "not a key of a 'cstr' plant");
  expect_error_at(replace(base, "  kind: linearised_plant\n", "  kind: linearised_plant\n  A: 1\n"),
                  3, "model.A", "not a key of a 'linearised_plant' model");
  expect_error_at(replace(base, "outputs: [1, 3]", "outputs: [1, 4]"), 11, "controller.outputs",
                  "indices in 1..3");
  expect_error_at(replace(base, "outputs: [1, 3]", "outputs: [3, 3]"), 11, "controller.outputs",
                  "distinct");
  expect_error_at(replace(base, "{outputs: [1, 3], inputs: [2]}", "{inputs: [3]}"), 14,
                  "estimator.disturbance.inputs", "indices in 1..2");
  expect_error_at(replace(base, "{outputs: [1, 3], inputs: [2]}", "{}"), 14,
                  "estimator.disturbance", "missing key 'outputs' or 'inputs'");
  // The reference has one entry per controlled output.
  expect_error_at(replace(base, "value: [0, 0]", "value: [0, 0, 0]"), 18, "reference", "");
}
