#pragma once
// The two-layer scheme without an MPC: the steady-state target (5) (x_r, u_r) for r and the LQR
// law around it, u = u_r + K(x − x_r), clipped to the input box (the seed's introduction: a
// target calculator feeding a regulator). No constraint on x is enforced, and the clip can
// violate the closed-loop guarantees: a baseline for the predictive controllers.
#include <memory>

#include "trackmpc/core/types.hpp"
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/controller.hpp"
#include "trackmpc/mpc/target.hpp"

namespace trackmpc::mpc {

struct TargetLqrSettings {
  Matrix Q;               ///< n x n SPD; empty = identity
  Matrix R;               ///< m x m SPD; empty = identity
  Matrix K;               ///< m x n gain (u = Kx); empty = LQR(Q, R)
  double lambda = 0.99;   ///< Z_s = λZ for the target, λ ∈ (0, 1)
  TargetSettings target;  ///< the calculator's weights (its lambda: as for the MPC controllers)
};

struct TargetLqrResult : ControlResult {
  bool target_admissible = false;  ///< r itself is reachable in Z_s
};

class TargetLqr final : public Controller {
 public:
  /// Throws InvalidArgument naming the argument (weights not SPD, λ outside (0, 1), ...).
  TargetLqr(const model::LinearModel& model, const Constraints& constraints,
            const TargetLqrSettings& settings = {},
            const estimation::DisturbanceModel& disturbance = {});
  ~TargetLqr() override;
  TargetLqr(TargetLqr&&) noexcept;
  TargetLqr& operator=(TargetLqr&&) noexcept;

  const char* name() const noexcept override { return "target_lqr"; }
  Index nx() const noexcept override;
  Index nu() const noexcept override;
  Index ny() const noexcept override;
  Index nd() const noexcept override;
  /// Real-time safe: one target QP, one matrix-vector product. When the target problem fails,
  /// the last target is kept (fallback SteadyInput before any succeeded: the centre of Z).
  const TargetLqrResult& control(const VectorCRef& x, const MatrixCRef& r,
                                 const VectorCRef& d_hat) noexcept override;
  const TargetLqrResult& control(const VectorCRef& x, const MatrixCRef& r) noexcept {
    return control(x, r, no_disturbance());
  }
  const TargetLqrResult& result() const noexcept override;
  void reset() noexcept override;

  const Matrix& K() const noexcept;
  const Matrix& P() const noexcept;  ///< the Riccati solution of the LQR for (Q, R)
  const TargetLqrSettings& settings() const noexcept;
  SteadyStateTarget& target() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackmpc::mpc
