#pragma once
// Shared pieces of the trackmpc subcommands: exit codes, error reporting, the progress bar.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>

#include "trackmpc/core/progress.hpp"
#include "trackmpc/io/plan.hpp"

namespace trackmpc::apps {

/// Exit codes of every subcommand (documented in docs/cli.md and `trackmpc --help`).
enum ExitCode : int {
  kExitOk = 0,           ///< done
  kExitFailed = 1,       ///< ran, but the result failed (a controller step did not solve, a plan
                         ///< is infeasible, a demo failed)
  kExitUsage = 2,        ///< bad command line
  kExitBadFile = 3,      ///< the input file cannot be read or is invalid (ParseError)
  kExitSetupFailed = 4,  ///< the file is valid but what it describes cannot be set up
  kExitWriteFailed = 5,  ///< the results could not be written
};

/// Runs a subcommand body, mapping trackmpc exceptions to exit codes and printing them as
/// "trackmpc <command>: error: ..." on stderr.
int guarded(const char* command, const std::function<int()>& body);

/// Throws ParseError (exit code 3) unless `file` is of the kind `command` takes, naming the
/// file's kind and the command that runs it (a plan file given to `sets`, a scenario to `plan`).
void expect_file_kind(const std::string& file, io::FileKind want, const char* command);

/// A one-line progress bar on stderr, drawn only when stderr is a terminal. While it lives (and
/// is enabled), the library's set-up reports on this thread (trackmpc/core/progress.hpp: the
/// stage and, e.g., the invariant set's iteration and LP) are shown as its status line.
class ProgressBar {
 public:
  ProgressBar(std::string label, bool enabled);
  ~ProgressBar();
  void update(long done, long total);
  /// One status line ("label: text ...") for a step without a count, e.g. a set-up that computes
  /// invariant sets for seconds; replaced by the bar or erased by finish().
  void status(const std::string& text);
  void finish();

 private:
  std::string label_;
  bool enabled_;
  int last_permille_ = -1;
  bool drawn_ = false;
  bool status_only_ = false;
  std::unique_ptr<ProgressScope> scope_;
};

/// True if stderr is a terminal (the progress bar's default).
bool stderr_is_terminal();

/// `trackmpc run FILE`, also what each demo runs: one dispatcher by file kind (flight file, plan
/// file, closed-loop scenario with its sets and variants). Runs it, writes into `out` (empty:
/// out/<name>), prints the summary lines to `print` and returns the exit code; throws what
/// guarded() maps to exit codes 3 and 4.
int run_file(const std::string& file, const std::string& out, bool progress, std::ostream& print);

void add_check_command(CLI::App& app);
void add_plan_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_sets_command(CLI::App& app);

}  // namespace trackmpc::apps
