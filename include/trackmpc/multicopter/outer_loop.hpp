#pragma once
// The outer (translational) loop of a multicopter flown by MPC, and the cascaded PID baseline
// that users fly today (docs/flight.md).
//
// The prediction model is the translational dynamics in the flat outputs (theory.md F.2, J):
// per axis a triple integrator, state x = (p, v, a) ∈ R⁹ (position, velocity and the commanded
// mass-normalised thrust acceleration a = f z_B + g, world frame), input u = jerk j ∈ R³ held
// over one sample T_s (exact zero-order-hold discretisation):
//
//   p⁺ = p + T_s v + T_s²/2 a + T_s³/6 j,   v⁺ = v + T_s a + T_s²/2 j,   a⁺ = a + T_s j,
//
// and an unknown constant acceleration disturbance d (wind force over mass, thrust and mass
// error) that enters like a: p⁺ += T_s²/2 d, v⁺ += T_s d (the seed's (10), B_d; D_d = 0).
// The outputs are the whole state (C = I): p and v are measured, a is the loop's own command.
//
// Constraints keep the real vehicle inside its limits (Z, all polyhedral):
//   thrust   f = ‖a − g‖ ∈ [f_lo, f_hi]: a_z + g ≥ f_lo and a_z + g ≤ f_hi cos θ_max (then every
//            point of the tilt cone below that plane has ‖a − g‖ ≤ f_hi);
//   tilt     ∠(a − g, e_z) ≤ θ_max: the circle of radius tan θ_max (a_z + g) replaced by the
//            inscribed regular polygon with `cone_facets` sides (an inner approximation),
//            imposed on the acceleration reached at the end of each sample, a⁺ = a + T_s j:
//            cos φ_k a⁺_x + sin φ_k a⁺_y ≤ tan θ_max cos(π/K) (a⁺_z + g), φ_k = 2πk/K;
//   rates    ‖ω_xy‖ = ‖j_⊥‖/f ≤ ω_max (flatness map) holds when ‖j‖ ≤ ω_max f_lo: the jerk
//            box |j_i| ≤ ω_max f_lo/√3;
//   velocity |v_i| ≤ v_max, position inside the flight volume.
// With these, any (x, u) the MPC applies is flown by the inner loop within thrust, tilt and
// body-rate limits (up to the inner loop's tracking error).
#include <utility>

#include "trackmpc/core/types.hpp"
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/controller.hpp"
#include "trackmpc/multicopter/vehicle.hpp"

namespace trackmpc::multicopter {

struct TranslationalSettings {
  double sample_time = 0.02;  ///< T_s, s: the outer-loop period (50 Hz)
  double tilt_max = 0.6;      ///< θ_max, rad, in (0, π/2)
  /// f_hi = thrust_fraction · Vehicle::f_max: the rest is headroom for the attitude control.
  double thrust_fraction = 0.8;
  /// f_lo, mass-normalised (m/s²): at least Vehicle::f_min; 0 = max(f_min, 0.5 |g|) (a floor
  /// that keeps the jerk bound, which scales with f_lo, useful).
  double thrust_min = 0.0;
  /// ω_max given to the jerk bound = body_rate_fraction · Vehicle::omega_max (the rest is the
  /// attitude feedback's).
  double body_rate_fraction = 0.8;
  int cone_facets = 8;  ///< K >= 3 sides of each tilt polygon
  /// The MPC for tracking's terminal set Γ is built for Z_f: Z with its tilt polygon replaced by
  /// the largest regular polygon of `terminal_cone_facets` sides (normals at 2πj/K_f or
  /// π/K + 2πj/K_f) inscribed in it, so Z_f ⊆ Z and Γ has fewer rows (docs/flight.md
  /// "Terminal ingredients"). 0: Γ for Z itself. 6 (a hexagon in the octagon): 604 rows
  /// instead of 708 at λ = 0.7, the same flights.
  int terminal_cone_facets = 6;
  Vector3 position_min = Vector3(-50.0, -50.0, -50.0);  ///< flight volume, m
  Vector3 position_max = Vector3(50.0, 50.0, 50.0);
  double velocity_max = 5.0;     ///< |v_i| <= v_max, m/s
  double disturbance_max = 3.0;  ///< |d_i| <= d_max, m/s² (the MPC's terminal set holds for it)

  /// Throws InvalidArgument naming the field (settings.<name>).
  void validate() const;
};

/// The outer loop's model, constraints and disturbance model (see the header comment).
struct TranslationalDesign {
  explicit TranslationalDesign(model::LinearModel m) : model(std::move(m)) {}
  model::LinearModel model;      ///< n = 9 (p, v, a), m = 3 (j), p = 9 (C = I)
  mpc::Constraints constraints;  ///< boxes on p, v, a, j and the thrust-cone rows
  /// Z_f ⊆ Z for the terminal set (terminal_cone_facets > 0; else empty: Γ for Z).
  mpc::Constraints terminal_constraints;
  estimation::DisturbanceModel disturbance;  ///< d ∈ R³ in v̇ (and p), |d_i| <= d_max
  double thrust_low = 0.0;                   ///< f_lo, m/s²
  double thrust_high = 0.0;                  ///< f_hi, m/s²
  double jerk_max = 0.0;                     ///< |j_i|, m/s³
  double acceleration_max_xy = 0.0;          ///< the box on a_x, a_y (implied by the cone)
  /// The limits to plan for (minimum_snap_plan, the replanner): 80 % of the MPC's ranges about
  /// hover, i.e. thrust in [f_lo + 0.2 (|g| − f_lo), |g| + 0.8 (f_hi cos θ_max − |g|)], ω_max =
  /// 0.8 × the design's body-rate share, v_max = 0.8 velocity_max: the margin is the inner
  /// loop's (the measured state must stay inside Z); a plan's tilt itself is not limited.
  Vehicle limits;
};

/// Set-up: builds the design for `vehicle` (validated). Throws InvalidArgument naming the field
/// when the limits leave no room (e.g. f_hi cos θ_max ≤ |g|: the vehicle cannot hover tilted).
TranslationalDesign translational_design(const Vehicle& vehicle,
                                         const TranslationalSettings& settings = {});

/// Gains of the cascaded position–velocity controller (PX4's multicopter position control,
/// mc_pos_control: P on position, PID on velocity giving an acceleration set-point; parameter
/// names MPC_XY_P, MPC_Z_P, MPC_{XY,Z}_VEL_{P,I,D}_ACC). Defaults: the PX4 parameter reference's
/// defaults (v1.12 and later), see docs/flight.md for how the demo's gains were tuned.
struct PositionPidSettings {
  double sample_time = 0.02;                             ///< s
  Vector3 position_gain = Vector3(0.95, 0.95, 1.0);      ///< 1/s
  Vector3 velocity_gain = Vector3(1.8, 1.8, 4.0);        ///< 1/s
  Vector3 velocity_integral = Vector3(0.4, 0.4, 2.0);    ///< 1/s²
  Vector3 velocity_derivative = Vector3(0.2, 0.2, 0.0);  ///< dimensionless
  double velocity_max = 5.0;                             ///< |v_sp,i| clipped to this, m/s
  bool feed_forward = true;   ///< add the plan's v_ref to v_sp and a_ref to a_sp
  double integral_max = 3.0;  ///< anti-windup: |∫ term_i| <= this, m/s²
  /// Acceleration set-point limits as PX4 applies them (thrust in [f_lo, f_hi], tilt ≤ θ_max,
  /// vertical first): the same numbers as the MPC's design.
  double tilt_max = 0.6;
  double thrust_low = 4.9;
  double thrust_high = 24.0;
  Vector3 gravity = Vector3(0.0, 0.0, -9.81);
  /// |j_i| of the jerk command that moves a towards the set-point within one sample (the same
  /// body-rate-derived bound as the MPC's; <= 0: unlimited).
  double jerk_max = 0.0;

  void validate() const;  ///< throws InvalidArgument naming the field
};

/// The baseline as an mpc::Controller on the outer model, so that sim::ClosedLoop flies it
/// exactly as it flies the MPC (same plant, inner loop, estimator input):
///   v_sp = K_p (p_ref − p) + v_ref,   e_v = v_sp − v,
///   a_sp = K_v e_v + K_i ∫e_v + K_d ė_v + a_ref     (then the thrust/tilt limits)
///   u = j = (a_sp − a)/T_s (clipped to |j_i| <= jerk_max)
/// x = (p, v, a) (9), r(k) = (p_ref, v_ref, a_ref) (9; column 0 of the window is read).
/// control() is real-time safe.
class PositionPid final : public mpc::Controller {
 public:
  explicit PositionPid(const PositionPidSettings& settings = {});
  const char* name() const noexcept override { return "position_pid"; }
  Index nx() const noexcept override { return 9; }
  Index nu() const noexcept override { return 3; }
  Index ny() const noexcept override { return 9; }
  Index nd() const noexcept override { return 0; }
  const mpc::ControlResult& control(const VectorCRef& x, const MatrixCRef& r,
                                    const VectorCRef& d_hat) noexcept override;
  using mpc::Controller::control;
  const mpc::ControlResult& result() const noexcept override { return result_; }
  void reset() noexcept override;
  const PositionPidSettings& settings() const noexcept { return settings_; }

 private:
  void limit_acceleration(Vector3& a_sp) const noexcept;
  PositionPidSettings settings_;
  mpc::ControlResult result_;
  Vector3 integral_ = Vector3::Zero();
  Vector3 previous_error_ = Vector3::Zero();
  bool primed_ = false;
};

}  // namespace trackmpc::multicopter
