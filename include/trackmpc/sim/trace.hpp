#pragma once
// The record of a closed-loop run: one row per sample k (time t_k = k·sample_time).
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/mpc/controller.hpp"

namespace trackmpc::sim {

/// Row k holds the sample at time(k): the plant state x(k), the applied input u(k), the measured
/// output y(k), the reference r(k) (the controller's outputs, usually y's size), the (artificial)
/// steady state x_s(k) the controller steered to and its output r_a(k) = y_s(k) (the target of (5),
/// or the artificial steady state of (8)), the estimates x̂(k), d̂(k) (zero columns without an
/// estimator), the controller's status, fallback, cost, QP iterations and the wall time of its call
/// in µs. x_end is the state after the last recorded step. All storage is allocated by the
/// constructor; recording never allocates.
struct Trace {
  Trace() = default;
  /// Allocates room for `capacity` samples. Throws InvalidArgument for negative sizes.
  /// nx_s: size of x_s (default: nx_hat if > 0, else nx); nr: size of r and r_a (default ny).
  Trace(Index capacity, Index nx, Index nu, Index ny, Index nx_hat = 0, Index nd = 0,
        Index nx_s = -1, Index nr = -1);

  Index capacity() const { return time.size(); }
  Index size() const { return rows; }  ///< samples recorded so far
  Index nx() const { return x.cols(); }
  Index nu() const { return u.cols(); }
  Index ny() const { return y.cols(); }
  Index nx_hat() const { return x_hat.cols(); }
  Index nd() const { return d_hat.cols(); }

  /// Number of recorded samples whose status is not a success (is_success()).
  Index failed_steps() const;
  /// Median and maximum of solve_time_us over the recorded samples (0 if none). Allocates.
  double solve_time_median_us() const;
  double solve_time_max_us() const;

  Vector time;  ///< s
  RowMatrix x, u, y, r, x_s, r_a, x_hat, d_hat;
  Vector x_end;  ///< the plant state after the last recorded step
  std::vector<Status> status;
  std::vector<mpc::Fallback> fallback;
  Vector cost;                  ///< optimal cost of the controller's problem (NaN if it has none)
  std::vector<int> iterations;  ///< QP iterations of the controller call
  Vector solve_time_us;         ///< wall time of the controller call, µs
  Index rows = 0;
};

}  // namespace trackmpc::sim
