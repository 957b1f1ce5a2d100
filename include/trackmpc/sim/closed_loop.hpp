#pragma once
// The closed-loop runner: plant + (optional) estimator + controller, one sample at a time.
//
// The three parts are plain callables so that any controller of mpc/ (or a user's own) can be
// plugged in without a common base class. Per sample k (t = k·sample_time):
//   1. y(k) = plant.measure()                       (the sensor, before u(k) is known)
//   2. (x̂, d̂) = estimate(y(k), u(k−1))             (skipped without an estimator: x̂ = x(k))
//   3. status = control(x̂, d̂, r(k), u(k), info)    (timed: Trace::solve_time_us)
//   4. record row k, then plant.step(u(k))
// run() allocates the trace; the loop itself allocates nothing beyond what the callables do.
#include <functional>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/sim/trace.hpp"

namespace trackmpc::sim {

/// What a controller reports besides its input. Sized by ClosedLoop (y_artificial has ny
/// entries, preset to r(k) so a controller without an artificial reference may leave it).
struct StepInfo {
  Vector y_artificial;  ///< r_a(k): the output of the steady state the controller steers to
  double cost = 0.0;    ///< optimal cost (NaN if none)
  int iterations = 0;   ///< solver iterations
};

/// The controller: from the state (or its estimate), the disturbance estimate (size 0 without
/// an estimator) and the reference, write u (size nu). Must not throw; a controller that cannot
/// solve returns a non-success Status and still writes its fallback input.
using ControlFn = std::function<Status(VectorCRef x, VectorCRef d_hat, VectorCRef r, VectorRef u,
                                       StepInfo& info)>;
/// The estimator: from the measurement y(k) and the previous input u(k−1) (0 at k = 0), write
/// the state and disturbance estimates x̂(k|k), d̂(k|k).
using EstimateFn =
    std::function<Status(VectorCRef y, VectorCRef u_prev, VectorRef x_hat, VectorRef d_hat)>;
/// r(t) into r (size ny).
using ReferenceFn = std::function<void(double t, VectorRef r)>;
/// Called after each sample with (samples done, total).
using ProgressFn = std::function<void(Index done, Index total)>;

/// The simulated plant as three callables (see io::make_plant for the scenario plant).
struct PlantFns {
  Index nx = 0, nu = 0, ny = 0;
  std::function<void(VectorRef x)> state;    ///< the true state x(k)
  std::function<void(VectorRef y)> measure;  ///< the measured output at the current state
  std::function<void(VectorCRef u)> step;    ///< x(k+1) from x(k) and u(k)
};

class ClosedLoop {
 public:
  /// `estimate` may be empty (state feedback); then nx_hat and nd must be 0 and the controller
  /// receives x(k). With an estimator, the controller receives x̂ (nx_hat entries, the
  /// controller's state dimension) and d̂ (nd entries). Throws InvalidArgument for missing
  /// callables or inconsistent sizes.
  ClosedLoop(PlantFns plant, ControlFn control, ReferenceFn reference, EstimateFn estimate = {},
             Index nx_hat = 0, Index nd = 0);

  /// Runs `steps` samples of `sample_time` s from the plant's current state. Allocates the
  /// trace. Throws InvalidArgument for steps < 1 or sample_time <= 0.
  Trace run(Index steps, double sample_time, const ProgressFn& progress = {});
  /// The same into a trace allocated by the caller (capacity >= steps, matching sizes); the loop
  /// does not allocate.
  void run(Index steps, double sample_time, Trace& trace, const ProgressFn& progress = {});

 private:
  PlantFns plant_;
  ControlFn control_;
  ReferenceFn reference_;
  EstimateFn estimate_;
  Index nx_hat_, nd_;
  Vector x_, y_, u_, u_prev_, r_, x_hat_, d_hat_;
  StepInfo info_;
};

}  // namespace trackmpc::sim
