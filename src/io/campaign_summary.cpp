// Aggregating campaign rows (order-independent: sorted by case index first) and writing
// cases.csv, summary.json, the failing cases and the worst cases' trajectories.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "io/campaign_impl.hpp"
#include "io/json_util.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io/run.hpp"
#include "trackmpc/io/scenario.hpp"
#include "trackmpc/io/write.hpp"

namespace trackmpc::io {
namespace {

using nlohmann::json;

void sort_rows(std::vector<CaseResult>& rows) {
  std::sort(rows.begin(), rows.end(),
            [](const CaseResult& a, const CaseResult& b) { return a.index < b.index; });
}

// Linear interpolation between order statistics (Hyndman & Fan 1996, definition 7).
double quantile(const std::vector<double>& sorted, double q) {
  const double h = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

// Metrics for which a larger value is a worse case.
bool ranks_cases(const std::string& metric) {
  static const std::vector<std::string> skip = {"steps", "nx", "nu", "ny",  "lyapunov_checked",
                                                "n",     "m",  "nz", "rows"};
  return std::find(skip.begin(), skip.end(), metric) == skip.end();
}

bool counts_in_statistics(const CaseResult& r);

// The `count` cases with the largest finite values of metric k (ties: lower index first).
std::vector<Index> worst_cases(const std::vector<CaseResult>& rows, std::size_t k,
                               std::size_t count) {
  std::vector<std::pair<double, Index>> v;
  for (const auto& r : rows) {
    if (counts_in_statistics(r) && k < r.values.size() && std::isfinite(r.values[k]))
      v.emplace_back(r.values[k], r.index);
  }
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  std::vector<Index> out;
  for (std::size_t i = 0; i < v.size() && i < count; ++i) out.push_back(v[i].second);
  return out;
}

// The cases the theorems speak about: a valid case with a feasible start ("ok" or "failed").
bool counts_in_statistics(const CaseResult& r) {
  return r.outcome == "ok" || r.outcome == "failed";
}

json metric_json(const std::vector<CaseResult>& rows, std::size_t k, const std::string& name) {
  std::vector<double> v;
  double sum = 0.0;  // in index order: the same rounding whatever order the rows came in
  for (const auto& r : rows) {
    if (counts_in_statistics(r) && k < r.values.size() && std::isfinite(r.values[k])) {
      v.push_back(r.values[k]);
      sum += r.values[k];
    }
  }
  json j;
  j["count"] = v.size();
  j["timing"] = Campaign::is_timing(name);
  if (v.empty()) return j;
  std::sort(v.begin(), v.end());
  j["min"] = v.front();
  j["mean"] = sum / static_cast<double>(v.size());
  j["q50"] = quantile(v, 0.5);
  j["q90"] = quantile(v, 0.9);
  j["q99"] = quantile(v, 0.99);
  j["max"] = v.back();
  if (ranks_cases(name)) j["worst"] = worst_cases(rows, k, 5);
  return j;
}

json checks_json(const detail::Checks& c) {
  auto tol = [](double v) { return std::isnan(v) ? json(false) : json(v); };
  return {{"feasibility", c.feasibility}, {"constraints", tol(c.constraints)},
          {"lyapunov", tol(c.lyapunov)},  {"target", tol(c.target)},
          {"offset", tol(c.offset)},      {"kkt", tol(c.kkt)}};
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char ch : s) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

bool writes_case(const CaseResult& r) {
  return r.outcome != "ok" && r.outcome != "initially_infeasible";
}

void make_dir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the directory (" + ec.message() + ")");
}

}  // namespace

std::string Campaign::summary_json(std::vector<CaseResult> rows, bool interrupted) const {
  sort_rows(rows);
  const Impl& c = *impl_;
  json j;
  j["kind"] = "campaign";
  j["name"] = c.name;
  j["description"] = c.description;
  j["file"] = c.file;
  j["campaign_kind"] = c.kind == CampaignKind::Qp ? "qp" : "closed_loop";
  j["seed"] = c.seed;
  j["cases"] = c.cases;
  j["finished"] = rows.size();
  j["interrupted"] = interrupted;
  j["checks"] = checks_json(c.checks);
  json counts = {
      {"ok", 0}, {"failed", 0}, {"initially_infeasible", 0}, {"invalid", 0}, {"setup_error", 0}};
  json by_check = json::object();
  json failing = json::array();
  for (const auto& r : rows) {
    counts[r.outcome] = counts.value(r.outcome, 0) + 1;
    if (writes_case(r)) failing.push_back(r.index);
    if (r.outcome != "failed") continue;
    std::stringstream ss(r.reasons);
    for (std::string item; std::getline(ss, item, ';');)
      by_check[item] = by_check.value(item, 0) + 1;
  }
  j["counts"] = counts;
  j["failed_checks"] = by_check;
  j["failing"] = failing;
  j["metrics"] = json::object();
  for (std::size_t k = 0; k < c.metrics.size(); ++k) {
    j["metrics"][c.metrics[k]] = metric_json(rows, k, c.metrics[k]);
  }
  if (c.kind == CampaignKind::ClosedLoop) {
    double steps = 0.0;
    for (const auto& r : rows) steps += std::isfinite(r.values[0]) ? r.values[0] : 0.0;
    j["closed_loop_steps"] = steps;
  }
  j["cases_csv"] = "cases.csv";
  return j.dump(2);
}

std::string Campaign::cases_csv(std::vector<CaseResult> rows) const {
  sort_rows(rows);
  std::ostringstream os;
  os << "index,outcome,reasons";
  for (const auto& m : impl_->metrics) os << "," << m;
  os << "\n";
  for (const auto& r : rows) {
    os << r.index << "," << r.outcome << "," << csv_field(r.reasons);
    for (std::size_t k = 0; k < impl_->metrics.size(); ++k) {
      const double v = k < r.values.size() ? r.values[k] : detail::kNaN;
      os << "," << (std::isnan(v) ? std::string("nan") : detail::number_text(v));
    }
    os << "\n";
  }
  return os.str();
}

namespace {

// The worst cases' trajectories, replayed through run_scenario (what `trackmpc run` does), into
// dir/worst/case_<i>/; returns their entries for summary.json.
json write_worst_cases(const Campaign& campaign, const Campaign::Impl& impl,
                       const std::filesystem::path& dir, const std::vector<CaseResult>& rows,
                       Index worst) {
  json out = json::array();
  if (impl.kind != CampaignKind::ClosedLoop || worst <= 0) return out;
  std::vector<Index> chosen;
  for (const char* metric : {"target_distance", "rms_error"}) {
    const auto it = std::find(impl.metrics.begin(), impl.metrics.end(), metric);
    const auto k = static_cast<std::size_t>(it - impl.metrics.begin());
    for (const Index i : worst_cases(rows, k, static_cast<std::size_t>(worst))) {
      if (std::find(chosen.begin(), chosen.end(), i) == chosen.end()) chosen.push_back(i);
    }
  }
  for (const Index i : chosen) {
    const std::filesystem::path d = dir / "worst" / ("case_" + std::to_string(i));
    const std::string text = campaign.case_text(i);
    const Scenario s = parse_scenario(text, (d / "case.yaml").string());
    const RunResult run = run_scenario(s);
    make_dir(d);
    write_text_atomic(d / "case.yaml", text);
    write_run_files(d, s, run);
    out.push_back({{"index", i}, {"dir", "worst/case_" + std::to_string(i)}});
  }
  return out;
}

}  // namespace

void Campaign::write(const std::filesystem::path& dir, const std::vector<CaseResult>& rows,
                     bool interrupted, Index worst) const {
  // The whole folder at once (write.hpp): filled as a temporary sibling and exchanged with the
  // previous result in one rename, so a kill leaves either the old result or the new one.
  write_directory_atomic(dir, [&](const std::filesystem::path& tmp) {
    write_text_atomic(tmp / "cases.csv", cases_csv(rows));
    json summary = json::parse(summary_json(rows, interrupted));
    bool any_failing = false;
    for (const auto& r : rows) {
      if (!writes_case(r)) continue;
      if (!any_failing) make_dir(tmp / "failing");
      any_failing = true;
      write_text_atomic(tmp / "failing" / ("case_" + std::to_string(r.index) + ".yaml"),
                        case_text(r.index));
    }
    summary["failing_dir"] = any_failing ? json("failing") : json(nullptr);
    summary["trajectories"] = write_worst_cases(*this, *impl_, tmp, rows, worst);
    write_text_atomic(tmp / "summary.json", summary.dump(2) + "\n");
  });
}

}  // namespace trackmpc::io
