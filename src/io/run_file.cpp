// What `trackmpc run` does with a closed-loop scenario file: its sets (a `sets:` section), its
// closed loop or one per variant, the expectations (`expect:`), and the files it writes.
#include <cmath>
#include <sstream>

#include "io/json_util.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io/run.hpp"

namespace trackmpc::io {
namespace {

using detail::periodic_json;
using detail::periodic_line;
using detail::statistics_json;
using detail::vec_json;
using nlohmann::json;

// Runs a variant's set-up step; its SetUpError says which variant it concerns.
template <typename F>
auto in_variant(const Scenario& v, F&& f) -> decltype(f()) {
  if (v.variant.empty()) return f();
  try {
    return f();
  } catch (const SetUpError& e) {
    const std::string prefix = e.file() + ":" + std::to_string(e.line()) + ":" +
                               std::to_string(e.column()) + ": " + e.key() + ": ";
    throw SetUpError(
        e.file(), e.line(), e.column(), e.key(),
        std::string(e.what()).substr(prefix.size()) + " (in variant '" + v.variant + "')");
  }
}

// The sentence for a statistic outside [lo, hi], or "" inside.
std::string outside(const char* name, double value, const ExpectedRange& r) {
  if (value >= r.min && value <= r.max) return "";
  std::ostringstream os;
  os << name << " = " << value << ", expected ";
  if (std::isinf(r.min)) {
    os << "at most " << r.max;
  } else if (std::isinf(r.max)) {
    os << "at least " << r.min;
  } else {
    os << "between " << r.min << " and " << r.max;
  }
  return os.str();
}

void make_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the directory (" + ec.message() + ")");
}

// DIR/summary.json of a file with variants: kind "comparison", one entry per run.
void write_comparison(const std::filesystem::path& dir, const Scenario& s,
                      const ScenarioRuns& runs) {
  json j;
  j["kind"] = "comparison";
  j["name"] = s.name;
  j["description"] = s.description;
  j["file"] = s.file;
  j["scenario"] = json::parse(scenario_json(s));
  j["runs"] = json::array();
  for (std::size_t i = 0; i < runs.runs.size(); ++i) {
    const Scenario& v = s.variants[i];
    const RunResult& r = runs.runs[i];
    j["runs"].push_back({{"name", v.variant},
                         {"description", v.variant_description},
                         {"dir", v.variant},
                         {"trace", v.variant + "/trace.csv"},
                         {"statistics", statistics_json(r.statistics)},
                         {"periodic", r.periodic ? periodic_json(*r.periodic) : json(nullptr)},
                         {"expectations_met", r.unmet.empty()},
                         {"unmet_expectations", r.unmet}});
  }
  if (!runs.sets_json.empty()) j["sets"] = "sets.json";
  j["expectations_met"] = runs.ok();
  write_text_atomic(dir / "summary.json", j.dump(2) + "\n");
}

}  // namespace

std::vector<std::string> unmet_expectations(const Expectations& e, const TraceStatistics& st) {
  std::vector<std::string> out;
  const std::string f =
      outside("failed_steps", static_cast<double>(st.failed_steps), e.failed_steps);
  if (!f.empty()) out.push_back(f);
  if (e.max_constraint_violation) {
    const std::string m = outside("max_constraint_violation", st.max_constraint_violation,
                                  *e.max_constraint_violation);
    if (!m.empty()) out.push_back(m);
  }
  if (e.final_tracking_error) {
    const std::string t =
        outside("final_tracking_error", st.final_tracking_error, *e.final_tracking_error);
    if (!t.empty()) out.push_back(t);
  }
  return out;
}

void check_scenario(const Scenario& s) {
  (void)set_up(s);
  for (const Scenario& v : s.variants) in_variant(v, [&] { (void)set_up(v); });
}

bool ScenarioRuns::ok() const {
  for (const RunResult& r : runs) {
    if (!r.unmet.empty()) return false;
  }
  return true;
}

ScenarioRuns run_scenario_file(const Scenario& s, const sim::ProgressFn& progress) {
  ScenarioRuns out;
  if (s.sets.in_file) out.sets_json = compute_sets_json(s);
  if (s.variants.empty()) {
    out.runs.push_back(run_scenario(s, progress));
    return out;
  }
  check_scenario(s);  // every variant's set-up before the first one runs
  for (const Scenario& v : s.variants) {
    out.runs.push_back(in_variant(v, [&] { return run_scenario(v, progress); }));
  }
  return out;
}

void write_scenario_runs(const std::filesystem::path& dir, const Scenario& s,
                         const ScenarioRuns& runs) {
  // Every file of the run (traces, summaries, sets.json) is replaced as a whole.
  write_directory_atomic(dir, [&](const std::filesystem::path& tmp) {
    if (s.variants.empty()) {
      write_run_files(tmp, s, runs.runs.front());
    } else {
      for (std::size_t i = 0; i < runs.runs.size(); ++i) {
        make_directory(tmp / s.variants[i].variant);
        write_run_files(tmp / s.variants[i].variant, s.variants[i], runs.runs[i]);
      }
    }
    if (!runs.sets_json.empty()) write_text_atomic(tmp / "sets.json", runs.sets_json + "\n");
    if (!s.variants.empty()) write_comparison(tmp, s, runs);
  });
}

std::string scenario_runs_lines(const Scenario& s, const ScenarioRuns& runs) {
  std::ostringstream os;
  if (!runs.sets_json.empty()) os << sets_summary_lines(runs.sets_json);
  for (std::size_t i = 0; i < runs.runs.size(); ++i) {
    const RunResult& r = runs.runs[i];
    const TraceStatistics& st = r.statistics;
    os << s.name << (s.variants.empty() ? "" : "/" + s.variants[i].variant) << ": " << st.steps
       << " steps, " << st.failed_steps << " failed, max constraint violation "
       << st.max_constraint_violation << ", final |y - r| " << st.final_tracking_error
       << ", solve time median " << st.solve_time_median_us << " us, max " << st.solve_time_max_us
       << " us\n";
    if (r.periodic) {
      const Scenario& run = s.variants.empty() ? s : s.variants[i];
      os << periodic_line(*r.periodic,
                          run.controller_kind() == ControllerKind::HarmonicMpcForTracking);
    }
    for (const std::string& u : r.unmet) os << "  NOT as expected: " << u << "\n";
  }
  return os.str();
}

}  // namespace trackmpc::io
