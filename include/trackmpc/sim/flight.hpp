#pragma once
// A multicopter that flies (docs/flight.md): a planned trajectory tracked by an outer
// controller (the MPC for tracking, the standard tracking MPC, or the PX4-style PID baseline)
// on the translational model of multicopter/outer_loop.hpp, with an offset-free estimator,
// over the nonlinear vehicle under its inner loop (sim::FlightPlant), all through
// sim::ClosedLoop:
//
//   per outer sample k:  y = (p̃, ṽ, a) → estimator (x̂, d̂) → r(k..k+N) from the plan →
//                        controller → jerk j → FlightPlant: T_s/Δ inner steps of
//                        attitude control + mixer + vehicle → diagnostics of the sample.
//
// Set-up allocates and throws; step() allocates nothing but what the plant's own step does
// (nothing) and the ClosedLoop's trace (preallocated).
#include <memory>
#include <vector>

#include "trackmpc/estimation/offset_free_estimator.hpp"
#include "trackmpc/mpc/controller.hpp"
#include "trackmpc/mpc/mpc_for_tracking.hpp"
#include "trackmpc/mpc/reference.hpp"
#include "trackmpc/mpc/tracking_mpc.hpp"
#include "trackmpc/multicopter/airframe.hpp"
#include "trackmpc/multicopter/outer_loop.hpp"
#include "trackmpc/sim/closed_loop.hpp"
#include "trackmpc/sim/flight_plant.hpp"
#include "trackmpc/sim/multicopter_plant.hpp"

namespace trackmpc::sim {

enum class FlightControllerKind : std::uint8_t {
  MpcForTracking,  ///< Limon et al. 2008 with Γ = O^w_{∞,λ}: feasible whatever the plan
  TrackingMpc,     ///< the standard tracking MPC with the terminal set X_f(r) (6)
  Pid,             ///< multicopter::PositionPid (PX4-style cascade)
};
const char* to_string(FlightControllerKind kind) noexcept;
/// "mpc_for_tracking", "tracking_mpc", "pid"; throws InvalidArgument naming `name` otherwise.
FlightControllerKind flight_controller_kind(const std::string& name);

struct FlightControllerSettings {
  FlightControllerKind kind = FlightControllerKind::MpcForTracking;
  Index horizon = 20;  ///< N of the MPCs
  /// The MPCs: estimate the acceleration disturbance d and correct the prediction model with
  /// d̂ (the seed's (10)–(11)); false: the nominal model (the estimator still filters x).
  bool disturbance_model = true;
  multicopter::TranslationalSettings translational;
  /// Weights of the MPCs (per state (p, v, a), per jerk input); the offset weight on the
  /// artificial reference's position.
  Vector3 state_weight = Vector3(10.0, 1.0, 0.1);
  double input_weight = 0.01;
  double offset_weight = 1000.0;
  /// The plan's (p, v, a) over the whole horizon in the stage cost (docs/mpc.md, previewed
  /// references): ‖x(j) − r(k+j)‖² weighted by preview_weight per (p, v, a); V_O then uses
  /// r(k+N). The terminal ingredients are unchanged, so the QP stays feasible whatever the plan.
  bool preview = true;
  Vector3 preview_weight = Vector3(1000.0, 100.0, 1.0);
  /// The MPC for tracking's terminal ingredient (8e): InvariantSet (Γ = O^w_{∞,λ} for the
  /// terminal law u = K(x − x_s) + u_s) or Equality (x(N) = x_s, V_f = 0; Γ is not built).
  mpc::TerminalKind terminal = mpc::TerminalKind::InvariantSet;
  /// λ of both MPCs: the artificial (or target) steady states lie in λZ (theory.md A.2); with the
  /// disturbance model Γ then holds for the estimates d̂ of the box |d| <= d_max whose steady
  /// state lies in λZ. In (0, 1). 0.7 instead of the library's 0.99: Γ has 708 rows instead
  /// of 1128, the same flights (docs/flight.md "Terminal ingredients").
  double lambda = 0.7;
  /// The terminal law K = LQR(terminal_state_weight per (p, v, a), terminal_input_weight · I);
  /// the terminal cost P then solves the Lyapunov equation of A + BK with the stage weights,
  /// P = (A+BK)ᵀP(A+BK) + Q + KᵀRK, so V_f still decreases by the stage cost (Limon et al.
  /// 2008, Assumption 1). A faster K gives a Γ of fewer rows but a smaller one (docs/flight.md,
  /// "Terminal ingredients"). Zero (the default): the stage weights, K = LQR(Q, R) and P its
  /// Riccati solution.
  Vector3 terminal_state_weight = Vector3::Zero();
  double terminal_input_weight = 0.0;
  qp::QpSettings qp;
  /// The MPC for tracking's QP variables (mpc::MpcForTrackingSettings::qp_coordinates): Auto
  /// chooses the terminal-state coordinates for the default flight QP (docs/mpc.md).
  mpc::QpCoordinates qp_coordinates = mpc::QpCoordinates::Auto;
  /// Gilbert–Tan iterations for Γ / O_∞ (the 50 Hz triple integrator's slow LQR modes need
  /// a few hundred).
  int max_set_iterations = 1000;
  multicopter::PositionPidSettings pid;  ///< sample time, limits taken from the design
  estimation::KalmanSettings kalman;     ///< empty: the flight defaults (docs/flight.md)
};

/// The outer controller, its design and estimator (set-up).
struct FlightStack {
  multicopter::TranslationalDesign design;
  std::unique_ptr<mpc::Controller> controller;
  /// Always present for the MPCs (x = (p, v, a) from noisy (p, v)); with the disturbance model
  /// it also estimates d. The PID flies on it too (without d).
  std::unique_ptr<estimation::OffsetFreeEstimator> estimator;
  /// Γ of an MPC for tracking (to share with another stack of the same design and weights).
  std::shared_ptr<const mpc::InvariantSetForTracking> invariant_set;
};

/// Builds the stack for the controller's (nominal) airframe. `gamma`: a Γ computed before for
/// the same design and weights (FlightStack::invariant_set), reused instead of recomputed.
FlightStack make_flight_stack(const multicopter::Airframe& model,
                              const FlightControllerSettings& settings,
                              std::shared_ptr<const mpc::InvariantSetForTracking> gamma = {});

struct FlightSettings {
  double duration = 10.0;           ///< s
  Vector3 start = Vector3::Zero();  ///< initial position (at rest, level, hover thrust)
  MulticopterPlantSettings vehicle = default_vehicle();  ///< Δ, wind, noise
  FlightPlantSettings inner;                             ///< T_s, yaw, attitude gains
  /// The true vehicle relative to the controller's airframe (multicopter::perturbed).
  double mass_scale = 1.0, inertia_scale = 1.0, thrust_scale = 1.0;

  /// Δ = 2 ms (500 Hz), RK4 at 1 ms.
  static MulticopterPlantSettings default_vehicle();
};

/// Per-flight metrics (position error = true position − planned position r(k)).
struct FlightMetrics {
  Index samples = 0;
  double rms_position_error = 0.0, max_position_error = 0.0, final_position_error = 0.0;
  double saturated_time = 0.0;    ///< s with a rotor command outside its limits
  double max_tilt = 0.0;          ///< rad
  double max_body_rate_xy = 0.0;  ///< rad/s
  double max_thrust = 0.0;        ///< N
  Index failed_steps = 0;         ///< controller calls that were not Ok/Optimal
  Index fallback_steps = 0;       ///< of which a fallback input was applied
  double solve_time_median_us = 0.0, solve_time_max_us = 0.0;
  double rms_disturbance_error = 0.0;  ///< ‖d̂ − d_true‖ RMS over the second half (MPCs with d)
};

class Flight {
 public:
  /// The stack and the reference source must outlive the flight. Throws InvalidArgument for a
  /// plan of the wrong size (9 rows: p, v, a), a duration shorter than one sample, etc.
  Flight(const multicopter::Airframe& model, FlightStack& stack, mpc::Reference plan,
         const FlightSettings& settings);
  Flight(const multicopter::Airframe& model, FlightStack& stack, ReferenceSource& source,
         const FlightSettings& settings);

  /// One outer sample; Status::Working while samples remain, Ok after the last one.
  Status step();
  void run();  ///< the remaining samples, through ClosedLoop::run
  Index steps() const noexcept { return loop_->steps(); }
  Index sample() const noexcept { return loop_->sample(); }

  const Trace& trace() const noexcept { return loop_->trace(); }
  /// One entry per recorded sample.
  const std::vector<FlightDiagnostics>& diagnostics() const noexcept { return diagnostics_; }
  FlightMetrics metrics() const;
  MulticopterPlant& vehicle() noexcept { return vehicle_; }
  FlightPlant& plant() noexcept { return plant_; }
  const FlightSettings& settings() const noexcept { return settings_; }

 private:
  Flight(const multicopter::Airframe& model, FlightStack& stack, const FlightSettings& settings);
  ClosedLoopSettings loop_settings() const;
  void record() noexcept;  ///< the diagnostics of the sample the loop just took
  FlightSettings settings_;
  MulticopterPlant vehicle_;
  FlightPlant plant_;
  std::unique_ptr<ClosedLoop> loop_;
  std::vector<FlightDiagnostics> diagnostics_;
};

}  // namespace trackmpc::sim
