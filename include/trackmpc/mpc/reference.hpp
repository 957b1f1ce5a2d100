#pragma once
// Reference schedules (piecewise-constant r(k)), the seed's "redesign" remedy for the standard
// tracking MPC (a new horizon and terminal set for every setpoint, designed off-line when the
// setpoint changes are known a priori; Findeisen et al. 2000, Wan & Kothare 2003), and nominal
// closed-loop runs used by the demos, tests and Python bindings.
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/mpc_for_tracking.hpp"
#include "trackmpc/mpc/tracking_mpc.hpp"

namespace trackmpc::mpc {

/// r(k) = values[i] for starts[i] <= k < starts[i+1] (the last value holds forever).
class ReferenceSchedule {
 public:
  /// starts[0] must be 0, starts strictly increasing, values of one size and finite.
  ReferenceSchedule(std::vector<Index> starts, std::vector<Vector> values);
  /// A constant reference.
  explicit ReferenceSchedule(const Vector& value);

  /// Real-time safe.
  const Vector& at(Index k) const noexcept { return values_[segment(k)]; }
  /// Index of the segment that contains step k (real-time safe).
  std::size_t segment(Index k) const noexcept;
  std::size_t num_segments() const noexcept { return values_.size(); }
  const std::vector<Index>& starts() const noexcept { return starts_; }
  const std::vector<Vector>& values() const noexcept { return values_; }
  Index size() const noexcept { return values_.front().size(); }

 private:
  std::vector<Index> starts_;
  std::vector<Vector> values_;
};

/// One TrackingMpc per segment of a schedule, each with its own horizon (and its terminal set
/// X_f(r_i), placed by the controller at that segment's setpoint), all built at construction.
class RedesignedTrackingMpc {
 public:
  /// horizons: one per segment (or a single value for all). Throws like TrackingMpc.
  RedesignedTrackingMpc(const model::LinearModel& model, const Constraints& constraints,
                        const ReferenceSchedule& schedule, const std::vector<Index>& horizons,
                        const TrackingMpcSettings& settings = {});
  /// Real-time safe: the controller of the segment of step k, with r = schedule.at(k).
  const TrackingMpcResult& control(Index k, const VectorCRef& x) noexcept;
  TrackingMpc& controller(std::size_t segment) { return controllers_.at(segment); }
  const ReferenceSchedule& schedule() const noexcept { return schedule_; }

 private:
  ReferenceSchedule schedule_;
  std::vector<TrackingMpc> controllers_;
};

/// A nominal closed-loop run x(k+1) = A x(k) + B u(k) (+ B_d d) of a controller.
struct ClosedLoopTrace {
  Matrix x;     ///< n x (steps+1)
  Matrix u;     ///< m x steps
  Matrix r;     ///< p x steps, the reference
  Matrix y;     ///< p x steps, y = C x + D u
  Matrix r_a;   ///< p x steps: the artificial reference (MPC for tracking) or y_r of the target
  Matrix x_s;   ///< n x steps: the (artificial) steady state used
  Vector cost;  ///< optimal cost per step
  Vector solve_time_us;
  std::vector<Status> status;
  std::vector<Fallback> fallback;
  int failures = 0;  ///< steps whose status was not Optimal
};

/// Runs `steps` samples of `controller` on the plant `plant` from x0 with reference schedule.
/// Allocates the trace once; the loop itself calls the real-time control().
ClosedLoopTrace simulate(TrackingMpc& controller, const model::LinearModel& plant, const Vector& x0,
                         const ReferenceSchedule& reference, Index steps);
ClosedLoopTrace simulate(MpcForTracking& controller, const model::LinearModel& plant,
                         const Vector& x0, const ReferenceSchedule& reference, Index steps);
ClosedLoopTrace simulate(RedesignedTrackingMpc& controller, const model::LinearModel& plant,
                         const Vector& x0, Index steps);

}  // namespace trackmpc::mpc
