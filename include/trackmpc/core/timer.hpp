#pragma once
// A steady-clock stopwatch in microseconds (real-time safe).
#include <chrono>

namespace trackmpc {

class Stopwatch {
 public:
  Stopwatch() noexcept : start_(std::chrono::steady_clock::now()) {}
  void restart() noexcept { start_ = std::chrono::steady_clock::now(); }
  /// Microseconds since construction or the last restart().
  double elapsed_us() const noexcept {
    return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace trackmpc
