#include "trackmpc/core/progress.hpp"

#include <chrono>
#include <utility>
#include <vector>

namespace trackmpc {

struct ProgressScope::State {
  ProgressReporter reporter;
  std::chrono::steady_clock::duration min_interval;
  std::chrono::steady_clock::time_point last{};
  std::vector<std::string> stages;
};

namespace {

thread_local ProgressScope::State* current = nullptr;

std::string stage_text(const ProgressScope::State& s) {
  std::string text;
  for (const std::string& name : s.stages) {
    if (!text.empty()) text += " / ";
    text += name;
  }
  return text;
}

void emit(ProgressScope::State& s, const std::string& detail) {
  s.last = std::chrono::steady_clock::now();
  std::string line = stage_text(s);
  if (!detail.empty()) line += line.empty() ? detail : ": " + detail;
  s.reporter(line);
}

}  // namespace

ProgressScope::ProgressScope(ProgressReporter reporter, double min_interval_s)
    : previous_(current),
      state_(new State{std::move(reporter),
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(min_interval_s)),
                       {},
                       {}}) {
  current = state_.get();
}

ProgressScope::~ProgressScope() {
  current = previous_;
}

bool progress_enabled() noexcept {
  return current != nullptr && static_cast<bool>(current->reporter);
}

ProgressStage::ProgressStage(const std::string& name) {
  if (!progress_enabled()) return;
  current->stages.push_back(name);
  try {
    emit(*current, {});
  } catch (...) {  // a cancelling reporter: no destructor will pop the stage
    current->stages.pop_back();
    throw;
  }
  active_ = true;
}

ProgressStage::~ProgressStage() {
  if (active_ && current != nullptr && !current->stages.empty()) current->stages.pop_back();
}

void report_progress(const std::string& detail) {
  if (!progress_enabled()) return;
  ProgressScope::State& s = *current;
  if (std::chrono::steady_clock::now() - s.last < s.min_interval) return;
  emit(s, detail);
}

}  // namespace trackmpc
