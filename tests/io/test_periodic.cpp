// The periodic and harmonic MPC for tracking in scenario files (controller kinds
// periodic_mpc_for_tracking, harmonic_mpc_for_tracking; reference kind periodic):
// examples/periodic_tracking.yaml (the demo "periodic") reproduces its limit cycles, the
// settings are read into the library's structs, bad values are reported at their line, and
// `check` rejects what `run` rejects.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/io_test_files.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io.hpp"

namespace fs = std::filesystem;
using namespace trackmpc;
using test::replace;

namespace {

// The seed's double integrator under the periodic MPC, one period given as samples.
const char* const kPeriodic = R"(model:
  A: [[1, 1], [0, 1]]
  B: [[0, 0.5], [1, 0.5]]
  C: [[1, 0]]
constraints:
  x: {min: -5, max: 5}
  u: {min: -0.3, max: 0.3}
controller:
  kind: periodic_mpc_for_tracking
  N: 5
  S: 50
reference:
  kind: periodic
  shape: sine
  period: 20
  amplitude: 0.5
duration: 100
)";

void expect_parse_error(const std::string& text, int line, const std::string& key,
                        const std::string& words, const std::string& file = "bad.yaml") {
  try {
    io::parse_scenario(text, file);
    FAIL() << "no ParseError for:\n" << text;
  } catch (const io::SetUpError& e) {
    FAIL() << "a set-up error, expected a parse error: " << e.what();
  } catch (const ParseError& e) {
    test::expect_located(e, line, key, words);
  }
}

// check and run both reject the file with a SetUpError at `key` on `line`.
void expect_setup_error(const std::string& text, int line, const std::string& key,
                        const std::string& words) {
  const io::Scenario s = io::parse_scenario(text, "bad.yaml");
  for (int pass = 0; pass < 2; ++pass) {
    try {
      if (pass == 0) {
        io::check_scenario(s);
      } else {
        io::run_scenario(s);
      }
      ADD_FAILURE() << (pass == 0 ? "check" : "run") << " accepted:\n" << text;
    } catch (const io::SetUpError& e) {
      EXPECT_EQ(e.key(), key) << e.what();
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  }
}

}  // namespace

TEST(Periodic, ExampleSettingsAndReferences) {
  const io::Scenario s =
      io::load_scenario(fs::path(TRACKMPC_SOURCE_DIR) / "examples" / "periodic_tracking.yaml");
  ASSERT_EQ(s.variants.size(), 3u);
  EXPECT_EQ(s.controller_kind(), io::ControllerKind::PeriodicMpcForTracking);
  EXPECT_EQ(std::string(s.reference_kind()), "periodic");
  const auto& p = std::get<mpc::PeriodicMpcSettings>(s.controller);
  EXPECT_EQ(p.horizon, 5);
  EXPECT_EQ(p.period, 20);   // from the reference
  EXPECT_EQ(p.S.size(), 0);  // the library's default S = 100 I
  const Matrix& square = s.reference.samples();
  ASSERT_EQ(square.cols(), 20);
  for (Index j = 0; j < 20; ++j) EXPECT_EQ(square(0, j), j < 10 ? 4.5 : -2.0) << j;
  const io::Scenario& h = s.variants[2];
  EXPECT_EQ(h.controller_kind(), io::ControllerKind::HarmonicMpcForTracking);
  EXPECT_EQ(std::get<mpc::HarmonicMpcSettings>(h.controller).period, 20);
  const Matrix& sine = h.reference.samples();
  ASSERT_EQ(sine.cols(), 20);
  EXPECT_EQ(sine(0, 0), 0.0);
  EXPECT_NEAR(sine(0, 5), 7.0, 1e-12);
  EXPECT_NEAR(sine(0, 15), -7.0, 1e-12);
}

// The demo's numbers: every QP optimal, within Z, the limit cycle reached (x(k+T) = x(k),
// y = y_r over the last period), an offset left (neither reference is reachable), and the
// harmonic no better than the best periodic trajectory on the same sinusoid.
TEST(Periodic, ExampleConvergesToItsLimitCycles) {
  const io::ScenarioRuns runs = io::run_scenario_file(
      io::load_scenario(fs::path(TRACKMPC_SOURCE_DIR) / "examples" / "periodic_tracking.yaml"));
  ASSERT_EQ(runs.runs.size(), 3u);
  EXPECT_TRUE(runs.ok());
  for (const io::RunResult& r : runs.runs) {
    ASSERT_TRUE(r.periodic.has_value());
    const io::PeriodicStatistics& p = *r.periodic;
    EXPECT_EQ(r.statistics.failed_steps, 0);
    EXPECT_LE(r.statistics.max_constraint_violation, 1e-9);
    EXPECT_EQ(p.period, 20);
    EXPECT_LT(p.max_abs_x_k_plus_T_minus_x_k, 1e-4);
    EXPECT_LT(p.max_abs_y_minus_y_r, 1e-4);
    EXPECT_GT(p.offset_cost, 1.0);
    EXPECT_GT(p.max_abs_y_minus_r, 0.5);
    EXPECT_EQ(p.y_r_last.cols(), 20);
  }
  // Measured (as the C++ demo printed them): V_p = 2727.22 (square), 3168.45 (sine), V_h = 6274.35.
  EXPECT_NEAR(runs.runs[0].periodic->offset_cost, 2727.22, 0.01);
  EXPECT_NEAR(runs.runs[1].periodic->offset_cost, 3168.45, 0.01);
  EXPECT_NEAR(runs.runs[2].periodic->offset_cost, 6274.35, 0.01);
  EXPECT_GE(runs.runs[2].periodic->offset_cost, runs.runs[1].periodic->offset_cost - 1e-6);
  EXPECT_EQ(runs.runs[0].periodic->qp_variables, 48);  // N m + n + T m − 2n = 10 + 2 + 40 − 4
  EXPECT_EQ(runs.runs[2].periodic->qp_variables, 14);  // T-free: N m + 3(n+m) − 4n
}

TEST(Periodic, ReachableReferenceIsTrackedExactly) {
  const io::RunResult r = io::run_scenario(io::parse_scenario(kPeriodic));
  ASSERT_TRUE(r.periodic.has_value());
  EXPECT_EQ(r.statistics.failed_steps, 0);
  EXPECT_LT(r.periodic->max_abs_y_minus_r, 1e-4);
  EXPECT_LT(r.periodic->offset_cost, 1e-6);
  EXPECT_EQ(std::get<mpc::PeriodicMpcSettings>(r.resolved->controller).S(0, 0), 50.0);
}

TEST(Periodic, SettingsReadIntoTheLibrarysStructs) {
  const std::string text = replace(
      replace(kPeriodic, "kind: periodic_mpc_for_tracking", "kind: harmonic_mpc_for_tracking"),
      "  S: 50\n",
      "  S: 50\n  period: 20\n  facets: 40\n  lambda: 0.9\n  K: [[0, 0], [-0.1, -0.2]]\n"
      "  shift_warm_start: false\n  regularisation: 1.0e-8\n  tol_state: 1.0e-7\n"
      "  solver: {max_iterations: 77, tolerance: 1.0e-7}\n");
  const io::Scenario s = io::parse_scenario(text);
  const auto& h = std::get<mpc::HarmonicMpcSettings>(s.controller);
  EXPECT_EQ(h.period, 20);
  EXPECT_EQ(h.facets, 40);
  EXPECT_EQ(h.lambda, 0.9);
  EXPECT_EQ(h.K(1, 1), -0.2);
  EXPECT_FALSE(h.shift_warm_start);
  EXPECT_EQ(h.regularisation, 1e-8);
  EXPECT_EQ(h.tol_state, 1e-7);
  EXPECT_EQ(h.qp.max_iterations, 77);
  EXPECT_EQ(h.qp.tol_primal, 1e-7);
  EXPECT_NO_THROW(io::check_scenario(s));
  EXPECT_NE(io::describe(s).find("harmonic_mpc_for_tracking"), std::string::npos);
}

TEST(Periodic, BadValuesAreReportedAtTheirLine) {
  const std::string base = kPeriodic;
  const std::string with_period = replace(base, "  S: 50\n", "  S: 50\n  period: 20\n");
  expect_parse_error(replace(with_period, "period: 20\nreference", "period: 0\nreference"), 12,
                     "controller.period", "T >= 1");
  expect_parse_error(replace(with_period, "  period: 20\nreference", "  period: 10\nreference"), 12,
                     "controller.period", "the periodic reference's period, 20 samples");
  // Without a periodic reference the period must be given.
  expect_parse_error(
      replace(base, "  kind: periodic\n  shape: sine\n  period: 20\n  amplitude: 0.5\n",
              "  kind: sine\n  period: 20\n  amplitude: 0.5\n"),
      9, "controller", "missing key 'period'");
  expect_parse_error(replace(base, "  S: 50\n", "  S: 50\n  facets: 4\n"), 12, "controller.facets",
                     "not a key of a 'periodic_mpc_for_tracking'");
  expect_parse_error(replace(base, "  S: 50\n", "  S: 50\n  terminal: equality\n"), 12,
                     "controller.terminal", "not a key of");
  expect_parse_error(
      replace(replace(base, "periodic_mpc_for_tracking", "harmonic_mpc_for_tracking"), "  S: 50\n",
              "  S: 50\n  facets: -3\n"),
      12, "controller.facets", ">= 0");
  expect_parse_error(replace(base, "  S: 50\n", "  S: 50\n  solver: {kind: riccati_ipm}\n"), 12,
                     "controller.solver.kind", "dense active set");
  expect_parse_error(replace(base, "  S: 50\n", "  S: [[1, 2]]\n"), 11, "controller.S", "");
  expect_parse_error(replace(base, "shape: sine", "shape: triangle"), 14, "reference.shape",
                     "square, sine");
  expect_parse_error(replace(base, "  period: 20\n  amplitude", "  period: 1\n  amplitude"), 15,
                     "reference.period", "at least 2 samples");
  expect_parse_error(replace(base, "  shape: sine\n", "  shape: sine\n  samples: [1, 2]\n"), 13,
                     "reference", "exactly one of samples, shape");
  expect_parse_error(replace(base, "  amplitude: 0.5\n", "  amplitude: 0.5\n  high: 1\n"), 17,
                     "reference.high", "not a key of a 'sine' periodic reference");
  // The library's own checks, the same in check and run: the harmonic needs T >= 3, S SPD.
  const std::string harmonic =
      replace(base, "periodic_mpc_for_tracking", "harmonic_mpc_for_tracking");
  expect_setup_error(replace(replace(harmonic, "  S: 50\n", "  S: -1\n"), "x", "x"), 11,
                     "controller.S", "");
  // The sets are drawn for the tracking MPC and the MPC for tracking only.
  EXPECT_THROW(io::compute_sets_json(io::parse_scenario(base)), io::SetUpError);
}

TEST(Periodic, SamplesAndCsvReferences) {
  const std::string samples = replace(kPeriodic, "  shape: sine\n  period: 20\n  amplitude: 0.5\n",
                                      "  samples: [0, 1, 1, 0]\n");
  const io::Scenario s = io::parse_scenario(samples);
  EXPECT_EQ(std::get<mpc::PeriodicMpcSettings>(s.controller).period, 4);
  EXPECT_NO_THROW(io::check_scenario(s));
  const fs::path dir = fs::temp_directory_path() / "trackmpc_periodic_csv";
  fs::create_directories(dir);
  {
    std::ofstream(dir / "one_period.csv") << "t,r1\n0,0\n1,1\n2,1\n3,0\n";
    std::ofstream(dir / "uneven.csv") << "t,r1\n0,0\n1,1\n2.5,1\n";
  }
  const std::string csv = replace(kPeriodic, "  shape: sine\n  period: 20\n  amplitude: 0.5\n",
                                  "  file: one_period.csv\n");
  const io::Scenario c = io::parse_scenario(csv, (dir / "a.yaml").string());
  EXPECT_TRUE(c.reference.samples() == s.reference.samples());
  EXPECT_EQ(std::get<mpc::PeriodicMpcSettings>(c.controller).period, 4);
  EXPECT_NE(io::scenario_json(c).find("one_period.csv"), std::string::npos);
  expect_parse_error(replace(csv, "one_period.csv", "uneven.csv"), 14, "reference.file",
                     "j * sample_time", (dir / "a.yaml").string());
  fs::remove_all(dir);
}
