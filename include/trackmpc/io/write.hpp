#pragma once
// Results out: CSV traces and JSON summaries, written atomically.
//
// Every writer here puts its bytes into a temporary file in the destination's directory and
// then renames it over the destination (std::filesystem::rename, atomic on POSIX within one
// file system): a reader sees the old file or the complete new one, and an interrupted or
// failed write leaves no partial file behind. All of these allocate (not real-time code).
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "trackmpc/io/scenario.hpp"
#include "trackmpc/sim/trace.hpp"

namespace trackmpc::io {

/// Writes `text` to `path` atomically. Throws trackmpc::Error naming the path and the reason
/// (directory missing, permission, disk full, ...); the destination is then unchanged and no
/// temporary file remains.
void write_text_atomic(const std::filesystem::path& path, std::string_view text);

/// Writes a run's output folder as a whole: `fill(tmp)` writes every file into a fresh
/// temporary sibling of `dir` (".<name>.tmp-<pid>-<k>"), which then replaces `dir` in one
/// rename (an earlier `dir` is swapped out and removed, so no file of an earlier run, figures
/// included, stays beside the new results). Temporaries left by processes that no longer run
/// (killed mid-write) are removed first. An existing `dir` is replaced only if it is empty or an
/// earlier result (it has a summary.json); anything else is refused. Throws trackmpc::Error
/// naming `dir` (a file in the way, no permission, a folder that is not a result); `dir` is then
/// unchanged and no temporary remains. What `fill` throws is rethrown the same way.
void write_directory_atomic(const std::filesystem::path& dir,
                            const std::function<void(const std::filesystem::path&)>& fill);

/// The trace as CSV: a header "t,x1..,u1..,y1..,r1..,ra1..,xhat1..,dhat1..,status,cost,
/// solve_time_us" and one line per recorded sample (numbers round-trip exactly; status as
/// text, e.g. "optimal").
std::string trace_csv(const sim::Trace& trace);
void write_trace_csv(const std::filesystem::path& path, const sim::Trace& trace);

/// Statistics of a closed-loop run against the scenario's constraints.
struct TraceStatistics {
  Index steps = 0;
  Index failed_steps = 0;               ///< samples whose controller status is not a success
  double max_constraint_violation = 0;  ///< max over samples of constraint_violation(Z, x, u)
  double final_tracking_error = 0;      ///< ‖y(K) − r(K)‖_∞ at the last sample
  Vector final_tracking_errors;         ///< |y_i(K) − r_i(K)| of each controlled output
  double solve_time_median_us = 0;
  double solve_time_max_us = 0;
};
/// `outputs`: the controlled outputs (0-based columns of y compared with r); empty: all.
TraceStatistics trace_statistics(const sim::Trace& trace, const mpc::Constraints& constraints,
                                 const std::vector<Index>& outputs = {});

/// max(0, max_i (H_z (x,u) − h_z)_i): how far (x, u) lies outside Z (0 inside).
double constraint_violation(const mpc::Constraints& constraints, VectorCRef x, VectorCRef u);

/// The scenario as understood (every setting, defaults filled in) as a JSON object text.
std::string scenario_json(const Scenario& scenario);

/// DIR/summary.json of `trackmpc run`: {"kind": "closed_loop", "scenario": ..., "statistics":
/// ..., "trace": "trace.csv", "dimensions": ...}. `extra_json`, if not empty, is a JSON object
/// whose members are merged in (e.g. controller set-up facts). Written atomically.
void write_summary_json(const std::filesystem::path& path, const Scenario& scenario,
                        const TraceStatistics& statistics, const std::string& extra_json = "");

}  // namespace trackmpc::io
