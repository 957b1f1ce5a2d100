// `trackmpc check` is a dry run of the set-up: files that used to pass check and then fail run
// (or whose keys were silently ignored) are now rejected by check and run alike, at the key.
#include <gtest/gtest.h>

#include <string>
#include <variant>

#include "io/io_test_files.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io.hpp"

using namespace trackmpc;

namespace {

const char* const kBase = test::kBaseScenario;
using test::replace;

// 1-based line and column of the first occurrence of `needle` in `text`.
std::pair<int, int> where(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  const auto line_start = text.rfind('\n', pos);
  const int column = static_cast<int>(pos - (line_start == std::string::npos ? 0 : line_start + 1));
  int line = 1;
  for (std::size_t i = 0; i < pos; ++i) line += text[i] == '\n';
  return {line, column + 1};
}

// The file reads, but check_scenario and run_scenario both reject it with the same SetUpError
// at `at` (a substring of the text, `offset` characters before the expected position), naming
// `key` and `words`.
void expect_setup_error(const std::string& text, const std::string& at, const std::string& key,
                        const std::string& words, int offset = 0) {
  SCOPED_TRACE(text);
  const io::Scenario s = io::parse_scenario(text, "bad.yaml");
  auto [line, column] = where(text, at);
  column += offset;
  std::string check_what;
  try {
    io::check_scenario(s);
    ADD_FAILURE() << "check_scenario accepted the file";
  } catch (const io::SetUpError& e) {
    check_what = e.what();
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.key(), key) << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.column(), column) << e.what();
    const std::string prefix =
        "bad.yaml:" + std::to_string(line) + ":" + std::to_string(column) + ": " + key + ": ";
    EXPECT_EQ(check_what.rfind(prefix, 0), 0u) << check_what;
    EXPECT_NE(check_what.find(words), std::string::npos) << check_what;
  }
  try {
    io::run_scenario(s);
    ADD_FAILURE() << "run_scenario accepted the file";
  } catch (const io::SetUpError& e) {
    EXPECT_EQ(std::string(e.what()), check_what);
  }
}

// The file does not read at all (so neither check nor run get further).
void expect_parse_error(const std::string& text, const std::string& at, const std::string& key,
                        const std::string& words) {
  SCOPED_TRACE(text);
  const auto [line, column] = where(text, at);
  try {
    io::parse_scenario(text, "bad.yaml");
    ADD_FAILURE() << "parse_scenario accepted the file";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.column(), column) << e.what();
    EXPECT_NE(std::string(e.what()).find(key + ": "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Check, BaseFileSetsUp) {
  const io::Scenario s = io::parse_scenario(kBase, "ok.yaml");
  EXPECT_NO_THROW(io::check_scenario(s));
}

TEST(Check, OmittedStateBoxIsRejectedByCheckAsByRun) {
  // Used to pass check (the box defaulted to ±inf) and fail run. The key is not in the file, so
  // the error sits at the constraints map and says the default applied.
  const std::string text = replace(kBase, "  x: {min: -5, max: 5}\n", "");
  expect_setup_error(text, "u: {min", "constraints.x.min", "not in the file");
  // An infinite bound written in the file is reported at that bound.
  expect_setup_error(replace(kBase, "max: 5}", "max: .inf}"), ".inf", "constraints.x.max",
                     "finite");
}

TEST(Check, UnknownSolverKindIsAnError) {
  // Used to be accepted, ignored and written to summary.json.
  const std::string text = replace(kBase, "  N: 3\n", "  N: 3\n  solver: {kind: banana}\n");
  expect_parse_error(text, "banana", "controller.solver.kind",
                     "expected one of auto, dense_active_set, riccati_ipm, ocp_solver");
  for (const std::string& name : io::solver_names()) {
    const io::Scenario s = io::parse_scenario(replace(text, "banana", name));
    EXPECT_EQ(s.solver, name);
  }
}

TEST(Check, WeightsTheControllerRejects) {
  // R indefinite: the library's "settings.R" is reported at controller.R.
  expect_setup_error(replace(kBase, "  N: 3\n", "  N: 3\n  R: [[1, 2], [2, 1]]\n"), "[[1, 2]",
                     "controller.R", "positive definite");
  // Q only semidefinite: used to pass check (PSD was enough there), the controllers need Q ≻ 0.
  expect_setup_error(replace(kBase, "  N: 3\n", "  N: 3\n  Q: [1, 0]\n"), "[1, 0]\n",
                     "controller.Q", "positive definite");
  // The target's Q_s (the library's "settings.Q_s" of the target, not of the offset cost).
  expect_setup_error(replace(kBase, "  N: 3\n", "  N: 3\n  target: {Qs: 0}\n"), "0}",
                     "controller.target.Qs", "positive definite");
  // With offset_cost.T_scale the LQR is solved to form T = T_scale·P: its "R" is controller.R too.
  expect_setup_error(
      replace(kBase, "  N: 3\n", "  N: 3\n  R: [1, -1]\n  offset_cost: {T_scale: 10}\n"), "[1, -1]",
      "controller.R", "positive definite");
  // The offset cost's Q_s.
  expect_setup_error(
      replace(kBase, "  N: 3\n", "  N: 3\n  offset_cost: {kind: output_quadratic, Qs: -1}\n"), "-1",
      "controller.offset_cost.Qs", "positive definite");
}

TEST(Check, KeysOfAnotherKindAreErrors) {
  // Used to be read and ignored.
  const std::string tracking = replace(kBase, "kind: mpc_for_tracking", "kind: tracking_mpc");
  expect_parse_error(replace(tracking, "  N: 3\n", "  N: 3\n  offset_cost: {alpha: 3}\n"),
                     "offset_cost", "controller.offset_cost", "not a key of a 'tracking_mpc'");
  const std::string target = replace(kBase, "kind: mpc_for_tracking", "kind: target");
  expect_parse_error(target, "N: 3", "controller.N", "not a key of a 'target' controller");
  expect_parse_error(replace(kBase, "  N: 3\n", "  N: 3\n  offset_cost: {alpha: 3}\n"), "alpha",
                     "controller.offset_cost.alpha", "not a key of a 'state_quadratic'");
  // `none` is a terminal kind of the library (for the tracking MPC): it reads, and the MPC for
  // tracking rejects it at set-up, at the key.
  expect_setup_error(replace(kBase, "  N: 3\n", "  N: 3\n  terminal: none\n"), "none",
                     "controller.terminal", "needs a terminal constraint");
  expect_parse_error(replace(kBase, "  N: 3\n", "  N: 3\n  terminal: equal\n"), "equal\n",
                     "controller.terminal", "expected one of invariant_set, equality, none");
}

TEST(Check, OffsetCostNamesAreTheLibrarysOneToOne) {
  for (const mpc::OffsetCost k : {mpc::OffsetCost::StateQuadratic, mpc::OffsetCost::OutputQuadratic,
                                  mpc::OffsetCost::StateOneNorm, mpc::OffsetCost::StateInfNorm}) {
    const io::Scenario s = io::parse_scenario(
        replace(kBase, "  N: 3\n",
                "  N: 3\n  offset_cost: {kind: " + std::string(io::file_name(k)) + "}\n"));
    EXPECT_EQ(std::get<mpc::MpcForTrackingSettings>(s.controller).offset, k);
  }
  expect_parse_error(replace(kBase, "  N: 3\n", "  N: 3\n  offset_cost: {kind: one_norm}\n"),
                     "one_norm", "controller.offset_cost.kind", "is now 'state_one_norm'");
}

TEST(Check, OmittedKeysTakeTheLibrarysDefaults) {
  const io::Scenario s = io::parse_scenario(replace(kBase, "  N: 3\n", ""));
  const auto& c = std::get<mpc::MpcForTrackingSettings>(s.controller);
  const mpc::MpcForTrackingSettings library;
  EXPECT_EQ(c.horizon, library.horizon);
  EXPECT_EQ(c.Q.size(), 0);  // empty: the library's identity
  EXPECT_EQ(c.T.size(), 0);  // empty: the library's 100·P
  EXPECT_EQ(c.qp.max_iterations, library.qp.max_iterations);
  EXPECT_EQ(c.qp.tol_primal, library.qp.tol_primal);
  EXPECT_EQ(s.sets.horizons, std::vector<int>{static_cast<int>(library.horizon)});
  EXPECT_NO_THROW(io::check_scenario(s));
}

TEST(Check, EstimatorSetUp) {
  const std::string custom =
      std::string(kBase) + "estimator:\n  kind: offset_free\n  Bd: [[0], [1]]\n  Cd: [[0]]\n";
  // Without d_max the MPC's terminal set cannot be computed: used to pass check.
  // The key is not in the file: reported at the estimator's map (its first key).
  expect_setup_error(custom, "kind: offset_free", "estimator.d_max", "not in the file");
  EXPECT_NO_THROW(io::check_scenario(io::parse_scenario(custom + "  d_max: [0.1]\n")));
  // An output disturbance on the double integrator is not detectable (theory.md D).
  expect_setup_error(std::string(kBase) +
                         "estimator:\n  kind: offset_free\n  disturbance: output\n"
                         "  d_max: [0.1]\n",
                     "output", "estimator.disturbance", "detectab");
  // Kalman covariances are the estimator's ("settings.Rv" -> estimator.Rv).
  expect_setup_error(custom + "  d_max: [0.1]\n  Rv: 0\n", "Rv: 0", "estimator.Rv", "definite", 4);
}

TEST(Check, PolytopeRowsAreTheConstraints) {
  const std::string text = replace(
      kBase, "  u: {min: -0.3, max: 0.3}\n",
      "  u: {min: -0.3, max: 0.3}\n  polytopes:\n    - {over: x, H: [[1, 1]], h: [.inf]}\n");
  expect_setup_error(text, "- {over", "constraints.polytopes", "finite");
}

TEST(Check, TargetLqrControllerThroughTheSameSetUp) {
  const std::string text = replace(replace(kBase, "kind: mpc_for_tracking", "kind: target"),
                                   "  N: 3\n", "  Q: 1\n  R: 1\n  target: {Qs: 100}\n");
  const io::Scenario s = io::parse_scenario(text);
  ASSERT_EQ(s.controller_kind(), io::ControllerKind::Target);
  EXPECT_DOUBLE_EQ(std::get<mpc::TargetLqrSettings>(s.controller).target.Q_s(0, 0), 100.0);
  const io::SetUp setup = io::set_up(s);
  EXPECT_STREQ(setup.controller->name(), "target_lqr");
  const io::RunResult r = io::run_scenario(s);
  EXPECT_EQ(r.statistics.failed_steps, 0);
  EXPECT_GT(r.trace.y(r.trace.size() - 1, 0), 1.0);  // on its way from 0 to r = 4.5
  // An indefinite LQR weight is the controller's complaint, at controller.R.
  expect_setup_error(replace(text, "  R: 1\n", "  R: [1, -1]\n"), "[1, -1]", "controller.R",
                     "definite");
}

// controller.solver.kind chooses the controller's QP backend: every backend runs the seed's
// closed loop to the same inputs (within the IPM's tolerance) and the settings say which was used.
TEST(Check, SolverKindSelectsTheBackend) {
  const std::string text = std::string(kBase) + "";
  const io::RunResult dense = io::run_scenario(io::parse_scenario(text, "dense.yaml"));
  ASSERT_EQ(dense.trace.failed_steps(), 0);
  for (const char* kind : {"riccati_ipm", "ocp_solver", "dense_active_set"}) {
    SCOPED_TRACE(kind);
    const std::string with =
        replace(text, "  N: 3\n", std::string("  N: 3\n  solver: {kind: ") + kind + "}\n");
    const io::Scenario s = io::parse_scenario(with, "backend.yaml");
    const auto& settings = std::get<mpc::MpcForTrackingSettings>(s.controller);
    qp::Backend expected{};
    ASSERT_TRUE(qp::from_string(kind, expected));
    EXPECT_EQ(settings.backend, expected);
    const io::RunResult r = io::run_scenario(s);
    EXPECT_EQ(r.trace.failed_steps(), 0);
    const double du = (r.trace.u - dense.trace.u).cwiseAbs().maxCoeff();
    EXPECT_LT(du, 1e-6);
  }
  // The target + LQR controller has only its dense target QP.
  std::string target = replace(text, "kind: mpc_for_tracking\n  N: 3\n",
                               "kind: target\n  solver: {kind: riccati_ipm}\n");
  EXPECT_THROW(io::parse_scenario(target, "target.yaml"), ParseError);
}

// controller.preview (true/false or N) and controller.Q_preview, for both MPC kinds: check
// accepts exactly what run accepts, and rejects a preview without its weight, a weight without
// a preview, a bad weight and a preview other than N, each at its key.
TEST(Check, PreviewKeys) {
  const std::string tracking = replace(kBase, "kind: mpc_for_tracking", "kind: tracking_mpc");
  for (const std::string& base : {std::string(kBase), tracking}) {
    const std::string ok = replace(base, "  N: 3\n", "  N: 3\n  preview: true\n  Q_preview: 10\n");
    const io::Scenario s = io::parse_scenario(ok, "ok.yaml");
    EXPECT_NO_THROW(io::check_scenario(s));
    // run accepts it too (the tracking MPC with N = 3 from x0 = 0 cannot reach X_f(4.5) at
    // first, with or without preview: its fallback steps are not the preview's doing).
    const io::RunResult r = io::run_scenario(s);
    if (base == kBase) {
      EXPECT_EQ(r.statistics.failed_steps, 0);
    }
    EXPECT_NE(io::describe(s).find("preview r(k..k+3), Q_preview = 10*I1"), std::string::npos)
        << io::describe(s);
    // The integer N is the same as true; 0 and false are no preview.
    const io::Scenario s3 = io::parse_scenario(replace(ok, "preview: true", "preview: 3"));
    EXPECT_NO_THROW(io::check_scenario(s3));
    const io::Scenario off = io::parse_scenario(
        replace(replace(ok, "preview: true", "preview: false"), "  Q_preview: 10\n", ""));
    EXPECT_NO_THROW(io::check_scenario(off));
    // preview without Q_preview: the library's error, at the (missing) key.
    expect_setup_error(replace(ok, "  Q_preview: 10\n", ""), "kind:", "controller.Q_preview",
                       "required with settings.preview = 3");
    // Q_preview without preview, and a bad weight.
    expect_setup_error(replace(ok, "preview: true", "preview: false"), "10\n",
                       "controller.Q_preview", "given while settings.preview = 0");
    expect_setup_error(replace(ok, "Q_preview: 10", "Q_preview: -1"), "-1", "controller.Q_preview",
                       "positive semidefinite");
    // A preview other than N, or not a boolean / number: the file does not read.
    expect_parse_error(replace(ok, "preview: true", "preview: 5"), "5\n", "controller.preview",
                       "expected true, false or the horizon N = 3, got '5'");
    expect_parse_error(replace(ok, "preview: true", "preview: banana"), "banana",
                       "controller.preview", "expected true, false or the horizon N = 3");
    expect_parse_error(replace(ok, "Q_preview: 10", "Q_preview: [[2, 0]]"), "[[2, 0]]",
                       "controller.Q_preview", "expected a 1x1 matrix, got 1x2");
  }
  // `trackmpc sets` over other horizons than N: the sets do not depend on the preview cost.
  const io::Scenario ts = io::parse_scenario(
      replace(tracking, "  N: 3\n", "  N: 3\n  preview: true\n  Q_preview: 10\n") +
      "sets:\n  references: [-2]\n  horizons: [3, 5]\n");
  const std::string sets = io::compute_sets_json(ts);
  EXPECT_NE(sets.find("X_5(-2)"), std::string::npos);
  // The target + LQR controller has no preview.
  const std::string target = replace(kBase, "kind: mpc_for_tracking", "kind: target");
  expect_parse_error(replace(target, "  N: 3\n", "  preview: true\n"), "preview",
                     "controller.preview", "not a key of a 'target'");
}

// controller.solver.condensing: parsed into settings.condensing, the choice set-up made in the
// controller facts of summary.json (condensing and the solver that ran, backend), and the bad
// values rejected at their key.
TEST(Check, SolverCondensing) {
  const std::string text = kBase;
  for (const char* c : {"auto", "plain", "prestabilised"}) {
    SCOPED_TRACE(c);
    const std::string with =
        replace(text, "  N: 3\n", std::string("  N: 3\n  solver: {condensing: ") + c + "}\n");
    const io::Scenario s = io::parse_scenario(with, "condensing.yaml");
    qp::Condensing expected{};
    ASSERT_TRUE(qp::from_string(c, expected));
    EXPECT_EQ(std::get<mpc::MpcForTrackingSettings>(s.controller).condensing, expected);
    const io::RunResult r = io::run_scenario(s);
    EXPECT_EQ(r.trace.failed_steps(), 0);
    // N = 3 is well conditioned: auto keeps the plain condensed QP.
    const std::string used = std::string(c) == "prestabilised" ? "prestabilised" : "plain";
    EXPECT_NE(r.controller_json.find("\"condensing\":\"" + used + "\""), std::string::npos)
        << r.controller_json;
    // ... and the solver that ran: Auto keeps the dense active set at N = 3.
    EXPECT_NE(r.controller_json.find("\"backend\":\"dense_active_set\""), std::string::npos)
        << r.controller_json;
  }
  {
    const io::Scenario s = io::parse_scenario(
        replace(text, "  N: 3\n", "  N: 3\n  solver: {kind: riccati_ipm}\n"), "ipm.yaml");
    const io::RunResult r = io::run_scenario(s);
    EXPECT_NE(r.controller_json.find("\"backend\":\"riccati_ipm\""), std::string::npos)
        << r.controller_json;
    EXPECT_NE(r.controller_json.find("\"condensing\":\"none\""), std::string::npos)
        << r.controller_json;
  }
  expect_parse_error(replace(text, "  N: 3\n", "  N: 3\n  solver: {condensing: banana}\n"),
                     "banana", "controller.solver.condensing", "expected one of auto, plain");
  expect_parse_error(replace(text, "  N: 3\n", "  N: 3\n  solver: {condensing: none}\n"), "none}",
                     "controller.solver.condensing", "expected one of auto, plain");
  expect_parse_error(replace(text, "  N: 3\n",
                             "  N: 3\n  solver: {kind: riccati_ipm, condensing: prestabilised}\n"),
                     "prestabilised", "controller.solver.condensing", "dense_active_set");
  expect_parse_error(replace(text, "kind: mpc_for_tracking\n  N: 3\n",
                             "kind: target\n  solver: {condensing: plain}\n"),
                     "plain", "controller.solver.condensing", "tracking_mpc and mpc_for_tracking");
}

// controller.solver.coordinates: parsed into settings.qp_coordinates, echoed in the settings and
// the choice set-up made in the controller facts, bad values and other kinds rejected at the key.
TEST(Check, SolverCoordinates) {
  const std::string text = kBase;
  const std::tuple<const char*, mpc::QpCoordinates, const char*> given[] = {
      {"auto", mpc::QpCoordinates::Auto, "inputs"},
      {"inputs", mpc::QpCoordinates::Inputs, "inputs"},
      {"terminal_state", mpc::QpCoordinates::TerminalState, "terminal_state"}};
  RowMatrix u_inputs;
  for (const auto& [name, value, used] : given) {
    SCOPED_TRACE(name);
    const std::string with =
        replace(text, "  N: 3\n", std::string("  N: 3\n  solver: {coordinates: ") + name + "}\n");
    const io::Scenario s = io::parse_scenario(with, "coordinates.yaml");
    EXPECT_EQ(std::get<mpc::MpcForTrackingSettings>(s.controller).qp_coordinates, value);
    const io::RunResult r = io::run_scenario(s);
    EXPECT_EQ(r.trace.failed_steps(), 0);
    // The seed's N = 3 QP has too few variables for Auto to take (x(N), θ); forced, they give
    // the same closed loop (the same QP in other coordinates).
    EXPECT_NE(r.controller_json.find(std::string("\"qp_coordinates\":\"") + used + "\""),
              std::string::npos)
        << r.controller_json;
    if (u_inputs.size() == 0) u_inputs = r.trace.u;
    EXPECT_LT((r.trace.u - u_inputs).cwiseAbs().maxCoeff(), 1e-8);
  }
  expect_parse_error(replace(text, "  N: 3\n", "  N: 3\n  solver: {coordinates: states}\n"),
                     "states", "controller.solver.coordinates",
                     "expected one of auto, inputs, terminal_state");
  expect_parse_error(replace(text, "kind: mpc_for_tracking\n  N: 3\n",
                             "kind: tracking_mpc\n  N: 3\n  solver: {coordinates: inputs}\n"),
                     "inputs", "controller.solver.coordinates", "mpc_for_tracking controller only");
}
