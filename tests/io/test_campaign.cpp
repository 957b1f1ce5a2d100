// Campaigns (io/campaign.hpp): located errors in campaign files, reproducible case texts,
// metrics of the seed's double integrator, a deliberately broken controller found and replayed,
// order-independent aggregation, and the QP family checked against its construction.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "io_test_files.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io.hpp"

using namespace trackmpc;
namespace fs = std::filesystem;

namespace {

// The seed's double integrator under the MPC for tracking (N = 3), a switch from r0 to r1 at
// t = 31, x0 and both values varied.
const char* const kCampaign = R"(campaign:
  name: di
  cases: 12
  seed: 5
  checks: {lyapunov: 1.0e-6, target: 1.0e-3}
base:
  model:
    A: [[1, 1], [0, 1]]
    B: [[0, 0.5], [1, 0.5]]
    C: [[1, 0]]
  constraints:
    x: {min: -5, max: 5}
    u: {min: -0.3, max: 0.3}
  controller:
    kind: mpc_for_tracking
    N: 3
    offset_cost: {kind: state_quadratic, T_scale: 100}
  plant: {x0: [0, 0]}
  reference:
    kind: piecewise_constant
    steps:
      - {time: 0, value: 4.5}
      - {time: 31, value: -2}
  duration: 90
vary:
  - {path: "plant.x0", distribution: {uniform: {min: -1, max: 1}}}
  - {path: "reference.steps[0].value", distribution: {uniform: {min: -8, max: 8}}}
  - {path: "reference.steps[1].value", distribution: {normal: {mean: 0, std: 3}}}
)";

// The error message and line of parsing `text`.
std::pair<std::string, int> parse_error(const std::string& text) {
  try {
    (void)io::Campaign::parse(text, "bad.yaml");
  } catch (const ParseError& e) {
    return {e.what(), e.line()};
  }
  ADD_FAILURE() << "no ParseError";
  return {"", 0};
}

double value(const io::Campaign& c, const io::CaseResult& r, const std::string& metric) {
  const auto& names = c.metric_names();
  const auto it = std::find(names.begin(), names.end(), metric);
  EXPECT_NE(it, names.end()) << metric;
  return r.values.at(static_cast<std::size_t>(it - names.begin()));
}

// The seed's Fig. 1 as a campaign: the standard tracking MPC (6) with N = 3, r switching from
// about -2 to about 4.5 (X_3(r1) and X_3(r2) are disjoint, so it loses feasibility).
std::string broken_campaign() {
  std::string s = test::replace(kCampaign, "kind: mpc_for_tracking", "kind: tracking_mpc");
  s = test::replace(s, "    offset_cost: {kind: state_quadratic, T_scale: 100}\n", "");
  s = test::replace(s, "{uniform: {min: -8, max: 8}}", "{uniform: {min: -2.5, max: -1.5}}");
  return test::replace(s, "{normal: {mean: 0, std: 3}}", "{uniform: {min: 4, max: 4.8}}");
}

}  // namespace

TEST(Campaign, UnknownFieldPathIsReportedAtItsLine) {
  const std::string bad = test::replace(kCampaign, "path: \"reference.steps[1].value\"",
                                        "path: \"reference.steps[2].value\"");
  const auto [what, line] = parse_error(bad);
  EXPECT_EQ(line, 28) << what;
  EXPECT_NE(what.find("unknown field path 'reference.steps[2].value'"), std::string::npos) << what;
  EXPECT_NE(what.find("has 2 entries"), std::string::npos) << what;
  const auto [what2, line2] = parse_error(test::replace(kCampaign, "plant.x0", "plant.x9"));
  EXPECT_EQ(line2, 26) << what2;
  EXPECT_NE(what2.find("no key 'x9' in plant"), std::string::npos) << what2;
  const auto [what3, line3] = parse_error(test::replace(kCampaign, "plant.x0", "plant..x0"));
  EXPECT_EQ(line3, 26) << what3;
}

TEST(Campaign, ImpossibleDistributionsAndZeroCasesAreErrorsAtTheirLines) {
  auto check = [](const std::string& text, int line, const std::string& words) {
    const auto [what, l] = parse_error(text);
    EXPECT_EQ(l, line) << what;
    EXPECT_NE(what.find(words), std::string::npos) << what;
  };
  check(test::replace(kCampaign, "{min: -1, max: 1}", "{min: 1, max: -1}"), 26, "min > max");
  check(test::replace(kCampaign, "std: 3", "std: -3"), 28, "std < 0");
  check(test::replace(kCampaign, "{uniform: {min: -8, max: 8}}", "{choice: {values: []}}"), 27,
        "non-empty list");
  check(test::replace(kCampaign, "cases: 12", "cases: 0"), 3, "at least one case");
  check(test::replace(kCampaign, "seed: 5", "seeds: 5"), 4, "unknown key");
  // A base that is no scenario is reported at the base's own key (not at a line of the
  // generated case text), with the scenario parser's words.
  check(test::replace(kCampaign, "N: 3", "N: -3"), 16, "base.controller.N: expected a horizon");
}

TEST(Campaign, CaseTextsAreReproducibleScenariosWithTheSampledValues) {
  const io::Campaign c = io::Campaign::parse(kCampaign, "di.yaml");
  EXPECT_EQ(c.cases(), 12);
  EXPECT_EQ(c.case_text(3), io::Campaign::parse(kCampaign, "di.yaml").case_text(3));
  EXPECT_NE(c.case_text(3), c.case_text(4));
  EXPECT_NE(c.case_seed(3), c.case_seed(4));
  EXPECT_THROW((void)c.case_text(12), InvalidArgument);
  for (Index i = 0; i < c.cases(); ++i) {
    const io::Scenario s = io::parse_scenario(c.case_text(i), "case.yaml");
    EXPECT_EQ(s.name, "di_case_" + std::to_string(i));
    EXPECT_LE(s.plant.x0.cwiseAbs().maxCoeff(), 1.0);
    Vector r(1);
    s.reference.value(0.0, r);
    EXPECT_LE(std::abs(r(0)), 8.0);
    EXPECT_NE(r(0), 4.5);  // sampled, not the base's value
  }
  // Another seed gives other cases.
  const io::Campaign other = io::Campaign::parse(test::replace(kCampaign, "seed: 5", "seed: 6"));
  EXPECT_NE(other.case_text(0).substr(other.case_text(0).find('\n')),
            c.case_text(0).substr(c.case_text(0).find('\n')));
}

TEST(Campaign, MpcForTrackingOnTheDoubleIntegratorPassesEveryCheck) {
  const io::Campaign c = io::Campaign::parse(kCampaign, "di.yaml");
  int feasible_starts = 0;
  for (Index i = 0; i < c.cases(); ++i) {
    const io::CaseResult r = c.run_case(i);
    EXPECT_EQ(r.index, i);
    if (r.outcome == "initially_infeasible") continue;
    ++feasible_starts;
    EXPECT_EQ(r.outcome, "ok") << i << ": " << r.reasons;
    EXPECT_EQ(value(c, r, "steps"), 90);
    EXPECT_EQ(value(c, r, "failed_steps"), 0);
    EXPECT_EQ(value(c, r, "constraint_violations"), 0);
    EXPECT_GT(value(c, r, "lyapunov_checked"), 80);
    EXPECT_EQ(value(c, r, "lyapunov_violations"), 0);
    EXPECT_LE(value(c, r, "target_distance"), 1e-3);
    EXPECT_GE(value(c, r, "offset"), value(c, r, "target_distance") - 1e-9);
  }
  EXPECT_GE(feasible_starts, 8);
}

TEST(Campaign, TheStandardTrackingMpcFailsAndItsCaseReplaysTheFailure) {
  // The seed's Fig. 1: the tracking MPC (6) with N = 3 loses feasibility when r switches.
  const std::string broken = broken_campaign();
  const io::Campaign c = io::Campaign::parse(broken, "broken.yaml");
  int failed = 0;
  for (Index i = 0; i < c.cases(); ++i) {
    const io::CaseResult r = c.run_case(i);
    if (r.outcome != "failed") continue;
    ++failed;
    EXPECT_NE(r.reasons.find("feasibility"), std::string::npos) << r.reasons;
    // The case file replays it through the ordinary run.
    const io::RunResult run = io::run_scenario(io::parse_scenario(c.case_text(i), "case.yaml"));
    EXPECT_EQ(static_cast<double>(run.statistics.failed_steps), value(c, r, "failed_steps"));
    EXPECT_GT(run.statistics.failed_steps, 0);
  }
  EXPECT_GE(failed, 3);
}

TEST(Campaign, SummaryDoesNotDependOnTheOrderOfTheRows) {
  const io::Campaign c = io::Campaign::parse(kCampaign, "di.yaml");
  std::vector<io::CaseResult> rows;
  for (Index i = 0; i < c.cases(); ++i) rows.push_back(c.run_case(i));
  std::vector<io::CaseResult> shuffled = rows;
  std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937(3));
  EXPECT_EQ(c.summary_json(rows), c.summary_json(shuffled));
  EXPECT_EQ(c.cases_csv(rows), c.cases_csv(shuffled));
  const nlohmann::json s = nlohmann::json::parse(c.summary_json(rows));
  EXPECT_EQ(s["kind"], "campaign");
  EXPECT_EQ(s["finished"], 12);
  int total = 0;
  for (const auto& [k, v] : s["counts"].items()) total += v.get<int>();
  EXPECT_EQ(total, 12);
  const auto& m = s["metrics"]["rms_error"];
  EXPECT_LE(m["min"].get<double>(), m["q50"].get<double>());
  EXPECT_LE(m["q50"].get<double>(), m["q90"].get<double>());
  EXPECT_LE(m["q99"].get<double>(), m["max"].get<double>());
}

TEST(Campaign, WriteLeavesCasesSummaryAndReplayableFailingCases) {
  const std::string broken = broken_campaign();
  const io::Campaign c = io::Campaign::parse(broken, "broken.yaml");
  std::vector<io::CaseResult> rows;
  for (Index i = 0; i < c.cases(); ++i) rows.push_back(c.run_case(i));
  const fs::path dir = fs::temp_directory_path() / "trackmpc_test_campaign_write";
  fs::remove_all(dir);
  c.write(dir, rows, false, 1);
  EXPECT_TRUE(fs::exists(dir / "cases.csv"));
  const nlohmann::json s = nlohmann::json::parse(io::Campaign::parse(broken).summary_json(rows));
  ASSERT_FALSE(s["failing"].empty());
  for (const auto& i : s["failing"]) {
    const fs::path f = dir / "failing" / ("case_" + std::to_string(i.get<int>()) + ".yaml");
    ASSERT_TRUE(fs::exists(f)) << f;
    EXPECT_GT(io::run_scenario(io::load_scenario(f)).statistics.failed_steps, 0);
  }
  EXPECT_TRUE(fs::exists(dir / "worst"));
  fs::remove_all(dir);
}

TEST(Campaign, RandomSystemsAreExplicitInTheirCaseFiles) {
  const io::Campaign c = io::Campaign::load(fs::path(TRACKMPC_SOURCE_DIR) / "examples" /
                                            "campaigns" / "theorem1.yaml");
  for (Index i = 0; i < 4; ++i) {
    const io::Scenario s = io::parse_scenario(c.case_text(i), "case.yaml");
    EXPECT_GE(s.model.n(), 1);
    EXPECT_LE(s.model.n(), 6);
    EXPECT_LE(s.model.m(), 3);
    EXPECT_LE(s.model.p(), s.model.m());
    EXPECT_TRUE((s.plant.x0.array().abs() <= s.constraints.x_max.array()).all());
  }
}

// random_system.converging: the last reference value is approached by ten halving steps
// (the reference still ends constant); the system, x0 and the values are those of the same case
// without the key. A probability outside [0, 1] is an error at its line.
TEST(Campaign, ConvergingReferencesApproachTheLastValueGeometrically) {
  const fs::path file = fs::path(TRACKMPC_SOURCE_DIR) / "examples" / "campaigns" / "theorem1.yaml";
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "  converging: 0.3";
  ASSERT_NE(text.find(key), std::string::npos);
  const io::Campaign plain =
      io::Campaign::parse(test::replace(text, key, "  converging: 0.0"), file.string());
  const io::Campaign conv =
      io::Campaign::parse(test::replace(text, key, "  converging: 1.0"), file.string());
  for (Index i = 0; i < 6; ++i) {
    const io::Scenario a = io::parse_scenario(plain.case_text(i), "a.yaml");
    const io::Scenario b = io::parse_scenario(conv.case_text(i), "b.yaml");
    EXPECT_TRUE(a.model.A().isApprox(b.model.A(), 0.0)) << "case " << i;
    EXPECT_EQ(a.plant.x0, b.plant.x0) << "case " << i;
    const std::vector<Vector>& va = a.reference.values();
    const std::vector<Vector>& vb = b.reference.values();
    ASSERT_EQ(vb.size(), va.size() + 10) << "case " << i;
    const Vector& last = va.back();
    EXPECT_EQ(vb.back(), last);
    const Vector from = va.size() > 1 ? va[va.size() - 2] : Vector::Zero(last.size());
    for (std::size_t j = 0; j < 10; ++j) {
      const Vector expected = last + std::ldexp(1.0, -static_cast<int>(j)) * (from - last);
      EXPECT_LE((vb[va.size() - 1 + j] - expected).cwiseAbs().maxCoeff(), 1e-12) << "case " << i;
    }
    EXPECT_GT(b.duration, a.duration);
  }
  const auto [msg, line] = parse_error(test::replace(text, key, "  converging: 1.5"));
  EXPECT_NE(msg.find("random_system.converging"), std::string::npos) << msg;
  EXPECT_NE(msg.find("probability"), std::string::npos) << msg;
  EXPECT_GT(line, 20);
}

TEST(Campaign, QpCasesMatchTheirConstructionAndKktConditions) {
  const std::string text = R"(campaign: {name: qp, kind: qp, cases: 60, seed: 2}
qp: {n: [1, 4], m: [1, 2], horizon: [1, 6], infeasible: 0.3, duplicated_rows: 0.5,
     zero_width: 0.5, redundant: 0.5}
)";
  const io::Campaign c = io::Campaign::parse(text, "qp.yaml");
  int infeasible = 0, degenerate = 0;
  for (Index i = 0; i < c.cases(); ++i) {
    const io::CaseResult r = c.run_case(i);
    EXPECT_EQ(r.outcome, "ok") << i << ": " << r.reasons;
    EXPECT_EQ(value(c, r, "status_ok"), 1);
    if (value(c, r, "infeasible") == 1) {
      ++infeasible;
      EXPECT_LE(value(c, r, "certificate_residual"), 1e-6);
    } else {
      EXPECT_LE(value(c, r, "stationarity"), 1e-6);
      EXPECT_LE(value(c, r, "complementarity"), 1e-6);
    }
    degenerate +=
        value(c, r, "duplicated") + value(c, r, "zero_width") + value(c, r, "redundant") > 0;
  }
  EXPECT_GE(infeasible, 5);
  EXPECT_GE(degenerate, 30);
  const auto [what, line] =
      parse_error("campaign: {name: q, kind: qp, cases: 3}\nqp: {infeasible: 2}\n");
  EXPECT_EQ(line, 2) << what;
}
