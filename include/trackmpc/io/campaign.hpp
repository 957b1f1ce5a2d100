#pragma once
// Campaigns: many randomised cases of one base scenario (or of one random QP family), each run
// by the library and reduced to a row of metrics; rows aggregated into order-independent
// summary statistics. docs/campaigns.md describes the file format and every metric.
//
// The one implementation of the per-case logic and of the aggregation: the CLI (`trackmpc
// campaign`) and the Python backends (trackmpc.campaign: serial, processes, Dask) only
// distribute calls of Campaign::run_case(i) and hand the rows back to Campaign::summary_json()
// and write(). Case i depends only on (file, seed, i): its random numbers come from a generator
// seeded with a hash of the campaign seed and i, so any backend and worker count give the same
// rows (the solve times aside, which are measured).
//
// A closed-loop case is a scenario file: the base scenario's YAML with the sampled values
// written at their paths (case_text(i)), read by the ordinary scenario parser. The failing
// cases are written as these texts, so `trackmpc run failing/case_<i>.yaml` reproduces them.
// Everything here allocates and may throw (set-up code): ParseError with file and line for bad
// campaign files; run_case() itself reports what goes wrong in a case in its row.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "trackmpc/core/types.hpp"

namespace trackmpc::io {

/// What a case is: a closed loop of a scenario, or one random MPC QP checked against its KKT
/// conditions.
enum class CampaignKind { ClosedLoop, Qp };

/// One case's row: its outcome and one value per metric of Campaign::metric_names() (NaN when a
/// metric does not apply to the case).
struct CaseResult {
  Index index = 0;
  /// "ok", "failed" (a check failed: see `reasons`), "initially_infeasible" (the first
  /// control() call found no feasible plan: the theorems assume a feasible start), "invalid"
  /// (the case is not a valid scenario: a sampled value out of range) or "setup_error" (the
  /// library could not set it up).
  std::string outcome = "ok";
  std::string reasons;  ///< the failed checks, ';'-separated; the error text otherwise
  std::vector<double> values;
};

class Campaign {
 public:
  /// Reads a campaign file. Throws ParseError (file:line:column: key: what) for bad files:
  /// unknown keys or field paths, impossible distributions, zero cases, a base that is not a
  /// valid scenario.
  static Campaign load(const std::filesystem::path& path);
  /// Parses campaign text; `file` names it in errors and anchors relative paths (base_file,
  /// CSV references) at its directory.
  static Campaign parse(const std::string& text, const std::string& file = "<string>");

  ~Campaign();
  Campaign(Campaign&&) noexcept;
  Campaign& operator=(Campaign&&) noexcept;

  const std::string& name() const;
  const std::string& file() const;
  CampaignKind kind() const;
  Index cases() const;
  std::uint64_t seed() const;
  /// The metrics of this kind, the columns of cases.csv after index, outcome and reasons.
  const std::vector<std::string>& metric_names() const;
  /// The metrics that are measured times (different on every run, left out of comparisons).
  static bool is_timing(const std::string& metric);

  /// The seed of case i's random generators: splitmix64(splitmix64(seed) + i).
  std::uint64_t case_seed(Index i) const;
  /// Case i as a scenario file's text (closed-loop campaigns; a header comment says what it
  /// is); for QP campaigns a YAML description of the QP family's case. Throws for i outside
  /// [0, cases()).
  std::string case_text(Index i) const;
  /// Runs case i and computes its metrics; what goes wrong in the case is reported in the row
  /// (never thrown). Throws InvalidArgument for i outside [0, cases()).
  CaseResult run_case(Index i) const;

  /// summary.json (kind "campaign"): counts by outcome and by failed check, per metric the
  /// number of values, min, mean, quantiles 0.5/0.9/0.99, max and the worst cases, over the
  /// cases with a feasible start (outcome "ok" or "failed"; NaN values left out). The rows are
  /// sorted by index first, so the result does not depend on the order they arrive in.
  /// `interrupted`: the run was stopped early (rows holds the finished cases).
  std::string summary_json(std::vector<CaseResult> rows, bool interrupted = false) const;
  /// cases.csv: header index,outcome,reasons,<metrics>; one line per row, sorted by index.
  std::string cases_csv(std::vector<CaseResult> rows) const;
  /// Writes DIR/cases.csv, DIR/summary.json, DIR/failing/case_<i>.yaml for every case that is
  /// not "ok" or "initially_infeasible", and, for closed-loop campaigns, DIR/worst/case_<i>/
  /// (the scenario and its trace.csv + summary.json) for the worst `worst` cases by
  /// target_distance and by rms_error. The folder is replaced as a whole (write_directory_atomic:
  /// filled as a temporary sibling, one rename), so an interrupted write leaves the previous
  /// result; DIR must be empty, absent or an earlier result.
  void write(const std::filesystem::path& dir, const std::vector<CaseResult>& rows,
             bool interrupted = false, Index worst = 3) const;

  struct Impl;

 private:
  explicit Campaign(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackmpc::io
