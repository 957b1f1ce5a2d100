#pragma once
// The seed's "redesign" remedy for the standard tracking MPC: when the setpoints are known a
// priori, a TrackingMpc with its own horizon (and terminal set X_f(r_i)) is designed off-line
// for each of them (Findeisen et al. 2000, Wan & Kothare 2003). A Controller: control() uses the
// controller designed for the setpoint nearest to r(k).
#include <vector>

#include "trackmpc/core/types.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/controller.hpp"
#include "trackmpc/mpc/tracking_mpc.hpp"

namespace trackmpc::mpc {

class RedesignedTrackingMpc final : public Controller {
 public:
  /// setpoints: one or more (size p each, finite); horizons: one per setpoint or a single one
  /// for all. Builds every controller (throws like TrackingMpc).
  RedesignedTrackingMpc(const model::LinearModel& model, const Constraints& constraints,
                        std::vector<Vector> setpoints, const std::vector<Index>& horizons,
                        const TrackingMpcSettings& settings = {});

  const char* name() const noexcept override { return "redesigned_tracking_mpc"; }
  Index nx() const noexcept override { return controllers_.front().nx(); }
  Index nu() const noexcept override { return controllers_.front().nu(); }
  Index ny() const noexcept override { return controllers_.front().ny(); }
  Index nd() const noexcept override { return 0; }
  /// Real-time safe: the controller of the setpoint nearest to r(k) (∞-norm) with r(k).
  const TrackingMpcResult& control(const VectorCRef& x, const MatrixCRef& r,
                                   const VectorCRef& d_hat) noexcept override;
  const TrackingMpcResult& control(const VectorCRef& x, const MatrixCRef& r) noexcept {
    return control(x, r, no_disturbance());
  }
  const TrackingMpcResult& result() const noexcept override;
  void reset() noexcept override;

  /// The index of the controller control() would use for r (real-time safe).
  std::size_t select(const VectorCRef& r) const noexcept;
  TrackingMpc& controller(std::size_t i) { return controllers_.at(i); }
  const std::vector<Vector>& setpoints() const noexcept { return setpoints_; }

 private:
  std::vector<Vector> setpoints_;
  std::vector<TrackingMpc> controllers_;
  std::size_t last_ = 0;
};

}  // namespace trackmpc::mpc
