#include "trackmpc/sim/flight.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "trackmpc/core/error.hpp"
#include "trackmpc/model/riccati.hpp"

namespace trackmpc::sim {

const char* to_string(FlightControllerKind kind) noexcept {
  switch (kind) {
    case FlightControllerKind::MpcForTracking: return "mpc_for_tracking";
    case FlightControllerKind::TrackingMpc: return "tracking_mpc";
    case FlightControllerKind::Pid: return "pid";
  }
  return "unknown";
}

FlightControllerKind flight_controller_kind(const std::string& name) {
  for (auto k : {FlightControllerKind::MpcForTracking, FlightControllerKind::TrackingMpc,
                 FlightControllerKind::Pid}) {
    if (name == to_string(k)) return k;
  }
  throw InvalidArgument("controller.kind",
                        "expected mpc_for_tracking, tracking_mpc or pid, got '" + name + "'");
}

namespace {

Matrix diagonal9(const Vector3& w) {
  Vector d(9);
  d << Vector3::Constant(w(0)), Vector3::Constant(w(1)), Vector3::Constant(w(2));
  return d.asDiagonal();
}

/// Kalman defaults for (p̃, ṽ, a): cm-level position and cm/s velocity noise, a exact (the
/// loop's own command, a tiny variance keeps Rv ≻ 0); a slowly varying disturbance.
estimation::KalmanSettings flight_kalman(const estimation::KalmanSettings& given, Index nd) {
  estimation::KalmanSettings k = given;
  if (k.Qx.size() == 0) {
    Vector q(9);
    q << Vector3::Constant(1e-8), Vector3::Constant(1e-6), Vector3::Constant(1e-8);
    k.Qx = q.asDiagonal();
  }
  if (k.Qd.size() == 0 && nd > 0) k.Qd = 1e-4 * Matrix::Identity(nd, nd);
  if (k.Rv.size() == 0) {
    Vector r(9);
    r << Vector3::Constant(1e-4), Vector3::Constant(1e-4), Vector3::Constant(1e-8);
    k.Rv = r.asDiagonal();
  }
  return k;
}

/// The terminal law K = LQR(Q_f, R_f) and P = (A+BK)ᵀP(A+BK) + Q + KᵀRK (the stage weights Q,
/// R): V_f(x⁺) − V_f(x) = −ℓ(x, Kx) under the terminal law (Limon et al. 2008, Assumption 1).
/// Left empty (the MPCs' own LQR(Q, R)) when the terminal weights are zero.
void terminal_law(const FlightControllerSettings& s, const model::LinearModel& model,
                  const Matrix& Q, const Matrix& R, Matrix& K, Matrix& P) {
  const bool stage = s.terminal_state_weight.isZero(0.0) && s.terminal_input_weight == 0.0;
  if (stage) return;
  if (!s.terminal_state_weight.allFinite() || (s.terminal_state_weight.array() <= 0.0).any()) {
    throw InvalidArgument("settings.terminal_state_weight",
                          "expected three finite weights > 0 (or all zero with "
                          "terminal_input_weight = 0: the stage weights)");
  }
  if (!(s.terminal_input_weight > 0.0) || !std::isfinite(s.terminal_input_weight)) {
    throw InvalidArgument("settings.terminal_input_weight",
                          "expected a finite weight > 0 with terminal_state_weight given");
  }
  const Matrix Qf = diagonal9(s.terminal_state_weight);
  const Matrix Rf = s.terminal_input_weight * Matrix::Identity(3, 3);
  K = model::lqr(model.A(), model.B(), Qf, Rf).K;
  const Matrix A_cl = model.A() + model.B() * K;
  P = model::solve_discrete_lyapunov(A_cl, Q + K.transpose() * R * K);
}

/// The settings both MPC kinds share: horizon, stage weights, terminal ingredient, QP,
/// Gilbert–Tan cap, preview.
template <class MpcSettings>
MpcSettings common_mpc_settings(const FlightControllerSettings& s,
                                const model::LinearModel& model) {
  MpcSettings m;
  m.horizon = s.horizon;
  m.Q = diagonal9(s.state_weight);
  m.R = s.input_weight * Matrix::Identity(3, 3);
  m.terminal = s.terminal;
  m.lambda = s.lambda;
  terminal_law(s, model, m.Q, m.R, m.K, m.P);
  m.qp = s.qp;
  m.max_set_iterations = s.max_set_iterations;
  if (s.preview) {
    m.preview = s.horizon;
    m.Q_preview = diagonal9(s.preview_weight);
  }
  return m;
}

std::unique_ptr<mpc::Controller> make_mpc(
    const FlightControllerSettings& s, const multicopter::TranslationalDesign& d,
    std::shared_ptr<const mpc::InvariantSetForTracking> gamma,
    std::shared_ptr<const mpc::InvariantSetForTracking>& out) {
  const estimation::DisturbanceModel none;
  // The MPC reads the a-rows of its outputs as the kinematic acceleration a + d̂ (D_d = I there):
  // what a plan's acceleration means, so that the preview and the offset cost agree with the
  // steady state a_s = −d̂ (the estimator keeps D_d = 0: it measures the command a itself).
  estimation::DisturbanceModel corrected = d.disturbance;
  corrected.Dd.block(6, 0, 3, 3).setIdentity();
  const estimation::DisturbanceModel& dist = s.disturbance_model ? corrected : none;
  if (s.kind == FlightControllerKind::MpcForTracking) {
    mpc::MpcForTrackingSettings m = common_mpc_settings<mpc::MpcForTrackingSettings>(s, d.model);
    m.offset = mpc::OffsetCost::OutputQuadratic;
    Vector qs(9);
    qs << Vector3::Constant(s.offset_weight), Vector::Constant(6, 1e-2);
    m.Q_s = qs.asDiagonal();
    m.invariant_set = std::move(gamma);
    m.terminal_constraints = d.terminal_constraints;
    m.qp_coordinates = s.qp_coordinates;
    auto c = std::make_unique<mpc::MpcForTracking>(d.model, d.constraints, m, dist);
    out = c->shared_invariant_set();
    return c;
  }
  mpc::TrackingMpcSettings t = common_mpc_settings<mpc::TrackingMpcSettings>(s, d.model);
  t.invariant_set = std::move(gamma);
  auto c = std::make_unique<mpc::TrackingMpc>(d.model, d.constraints, t, dist);
  out = c->shared_invariant_set();
  return c;
}

}  // namespace

FlightStack make_flight_stack(const multicopter::Airframe& model,
                              const FlightControllerSettings& settings,
                              std::shared_ptr<const mpc::InvariantSetForTracking> gamma) {
  model.validate();
  if (settings.translational.tilt_max > model.tilt_max) {
    throw InvalidArgument(
        "settings.translational.tilt_max",
        "expected at most the airframe's tilt_max = " + std::to_string(model.tilt_max) +
            " rad, got " + std::to_string(settings.translational.tilt_max));
  }
  FlightStack stack{multicopter::translational_design(model.vehicle(), settings.translational),
                    nullptr, nullptr, nullptr};
  const multicopter::TranslationalDesign& d = stack.design;
  if (settings.kind == FlightControllerKind::Pid) {
    multicopter::PositionPidSettings p = settings.pid;
    p.sample_time = settings.translational.sample_time;
    p.tilt_max = settings.translational.tilt_max;
    p.thrust_low = d.thrust_low;
    p.thrust_high = d.thrust_high;
    p.gravity = model.gravity;
    p.jerk_max = d.jerk_max;
    p.velocity_max = settings.translational.velocity_max;
    stack.controller = std::make_unique<multicopter::PositionPid>(p);
    return stack;
  }
  if (settings.horizon < 1) {
    throw InvalidArgument("settings.horizon",
                          "expected N >= 1, got " + std::to_string(settings.horizon));
  }
  stack.controller = make_mpc(settings, d, std::move(gamma), stack.invariant_set);
  if (settings.disturbance_model) {
    stack.estimator = std::make_unique<estimation::OffsetFreeEstimator>(
        d.model, d.disturbance, flight_kalman(settings.kalman, 3));
  }
  return stack;
}

MulticopterPlantSettings FlightSettings::default_vehicle() {
  MulticopterPlantSettings s;
  s.sample_time = 0.002;
  s.internal_step = 0.001;
  return s;
}

Flight::Flight(const multicopter::Airframe& model, FlightStack& stack,
               const FlightSettings& settings)
    : settings_(settings),
      vehicle_(multicopter::perturbed(model, settings.mass_scale, settings.inertia_scale,
                                      settings.thrust_scale),
               settings.vehicle),
      plant_(vehicle_, model, settings.inner) {
  if (stack.controller == nullptr) {
    throw InvalidArgument("stack", "expected a stack made by make_flight_stack");
  }
  if (std::abs(settings.inner.sample_time - stack.design.model.sample_time()) > 1e-12) {
    throw InvalidArgument("settings.inner.sample_time",
                          "expected the outer model's sample time " +
                              std::to_string(stack.design.model.sample_time()) + " s, got " +
                              std::to_string(settings.inner.sample_time));
  }
  if (!settings.start.allFinite()) {
    throw InvalidArgument("settings.start", "expected a finite start position");
  }
  if (!(settings.duration >= settings.inner.sample_time) || !std::isfinite(settings.duration)) {
    throw InvalidArgument("settings.duration",
                          "expected a finite duration of at least one "
                          "outer sample, got " +
                              std::to_string(settings.duration));
  }
  vehicle_.reset(settings.start, Vector3::Zero(), Eigen::Quaterniond::Identity(), Vector3::Zero(),
                 vehicle_.hover_thrusts());
  if (stack.estimator) {
    Vector x0 = Vector::Zero(9);
    x0.head<3>() = settings.start;
    stack.estimator->reset(x0, Vector::Zero(stack.estimator->nd()));
  }
  diagnostics_.reserve(static_cast<std::size_t>(loop_settings().steps));
}

Flight::Flight(const multicopter::Airframe& model, FlightStack& stack, mpc::Reference plan,
               const FlightSettings& settings)
    : Flight(model, stack, settings) {
  loop_ = std::make_unique<ClosedLoop>(plant_, *stack.controller, std::move(plan), loop_settings(),
                                       stack.estimator.get());
}

Flight::Flight(const multicopter::Airframe& model, FlightStack& stack, ReferenceSource& source,
               const FlightSettings& settings)
    : Flight(model, stack, settings) {
  loop_ = std::make_unique<ClosedLoop>(plant_, *stack.controller, source, loop_settings(),
                                       stack.estimator.get());
}

ClosedLoopSettings Flight::loop_settings() const {
  ClosedLoopSettings s;
  s.sample_time = settings_.inner.sample_time;
  s.steps = static_cast<Index>(std::floor(settings_.duration / s.sample_time + 1e-9));
  return s;
}

void Flight::record() noexcept {
  // Reserved for every sample at construction: no allocation.
  if (static_cast<Index>(diagnostics_.size()) < loop_->sample()) {
    diagnostics_.push_back(plant_.last());
  }
}

Status Flight::step() {
  const Status s = loop_->step();
  record();
  return s;
}

void Flight::run() {
  loop_->run([this](Index, Index) { record(); });
}

FlightMetrics Flight::metrics() const {
  FlightMetrics m;
  const Trace& tr = trace();
  m.samples = tr.size();
  if (m.samples == 0) return m;
  double sum2 = 0.0, dsum2 = 0.0;
  Index dcount = 0;
  const double inner_dt = vehicle_.sample_time();
  for (Index k = 0; k < m.samples; ++k) {
    const double e = (tr.x.row(k).head<3>() - tr.r.row(k).head<3>()).norm();
    sum2 += e * e;
    m.max_position_error = std::max(m.max_position_error, e);
    const FlightDiagnostics& d = diagnostics_[static_cast<std::size_t>(k)];
    m.saturated_time += d.saturated_steps * inner_dt;
    m.max_tilt = std::max(m.max_tilt, d.tilt);
    m.max_body_rate_xy = std::max(m.max_body_rate_xy, d.body_rate_xy);
    m.max_thrust = std::max(m.max_thrust, d.thrust);
    if (tr.nd() == 3 && 2 * k >= m.samples) {
      dsum2 += (tr.d_hat.row(k).transpose() - d.disturbance).squaredNorm();
      ++dcount;
    }
  }
  m.rms_position_error = std::sqrt(sum2 / static_cast<double>(m.samples));
  const Index last = m.samples - 1;
  m.final_position_error = (tr.x_end.head<3>() - tr.r.row(last).head<3>().transpose()).norm();
  m.failed_steps = tr.failed_steps();
  m.fallback_steps =
      static_cast<Index>(std::count_if(tr.fallback.begin(), tr.fallback.begin() + m.samples,
                                       [](mpc::Fallback f) { return f != mpc::Fallback::None; }));
  m.solve_time_median_us = tr.solve_time_median_us();
  m.solve_time_max_us = tr.solve_time_max_us();
  if (dcount > 0) m.rms_disturbance_error = std::sqrt(dsum2 / static_cast<double>(dcount));
  return m;
}

}  // namespace trackmpc::sim
