#pragma once
// Progress of long set-up computations (invariant sets, condensing, factorisations), for a user
// who waits on a terminal. The library never prints: a caller installs a reporter for the
// current thread with ProgressScope; set-up code names what it is doing with ProgressStage and
// says how far it is with report_progress(). Without a scope both cost one thread-local load.
// Not for the real-time path (they build strings): only set-up code uses them.
#include <functional>
#include <memory>
#include <string>

namespace trackmpc {

/// Receives one line of text, such as "Gamma, the invariant set for tracking: iteration 12,
/// LP 40 of 96, 340 rows".
using ProgressReporter = std::function<void(const std::string& line)>;

/// Installs `reporter` for this thread until destruction, then restores the previous one
/// (scopes nest). A line reaches the reporter when a stage begins, and otherwise at most every
/// `min_interval_s` seconds.
class ProgressScope {
 public:
  explicit ProgressScope(ProgressReporter reporter, double min_interval_s = 0.1);
  ~ProgressScope();
  ProgressScope(const ProgressScope&) = delete;
  ProgressScope& operator=(const ProgressScope&) = delete;

  struct State;

 private:
  State* previous_;
  std::unique_ptr<State> state_;
};

/// A named stage of a set-up while it lives ("condensing the QP (N = 700)"); stages nest and
/// their names are joined by " / " in the lines. Its begin is reported at once.
class ProgressStage {
 public:
  explicit ProgressStage(const std::string& name);
  ~ProgressStage();
  ProgressStage(const ProgressStage&) = delete;
  ProgressStage& operator=(const ProgressStage&) = delete;

 private:
  bool active_ = false;
};

/// True if a reporter is installed on this thread (to skip building a report's text).
bool progress_enabled() noexcept;

/// Sends "stages: detail" to this thread's reporter, if any and if the last line is older than
/// the scope's interval. Exceptions thrown by the reporter propagate (a reporter may throw to
/// cancel a set-up).
void report_progress(const std::string& detail);

}  // namespace trackmpc
