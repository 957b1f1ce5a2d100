#include "trackmpc/multicopter/flat_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/multicopter/waypoints.hpp"

namespace trackmpc::multicopter {
namespace {

// Flat outputs of segment i at local time tau, of the trajectory scaled by T → kT (derivative d
// divided by k^d; the scaled trajectory's time is k times the original one).
void segment_output(const FlatTrajectory& tr, int i, double tau, double k,
                    FlatOutput& out) noexcept {
  const auto& p = tr.position();
  const double k1 = 1.0 / k, k2 = k1 * k1, k3 = k2 * k1, k4 = k2 * k2;
  out.position = p.evaluate_segment(i, tau, 0);
  out.velocity = p.evaluate_segment(i, tau, 1) * k1;
  out.acceleration = p.evaluate_segment(i, tau, 2) * k2;
  out.jerk = p.evaluate_segment(i, tau, 3) * k3;
  out.snap = p.evaluate_segment(i, tau, 4) * k4;
  if (tr.has_yaw_trajectory()) {
    const auto& y = tr.yaw();
    out.yaw = y.evaluate_segment(i, tau, 0)(0);
    out.yaw_rate = y.evaluate_segment(i, tau, 1)(0) * k1;
    out.yaw_acceleration = y.evaluate_segment(i, tau, 2)(0) * k2;
  } else {
    out.yaw = tr.constant_yaw();
    out.yaw_rate = 0.0;
    out.yaw_acceleration = 0.0;
  }
}

double wrap_pi(double a) {
  return std::remainder(a, 2.0 * M_PI);
}

}  // namespace

FlatTrajectory::FlatTrajectory(PiecewisePolynomial position, double yaw)
    : position_(std::move(position)), constant_yaw_(yaw) {
  if (position_.empty()) throw InvalidArgument("position", "expected a non-empty trajectory");
  if (!std::isfinite(yaw)) throw InvalidArgument("yaw", "expected a finite angle");
}

FlatTrajectory::FlatTrajectory(PiecewisePolynomial position, PiecewisePolynomial1 yaw)
    : position_(std::move(position)), yaw_(std::move(yaw)) {
  if (position_.empty()) throw InvalidArgument("position", "expected a non-empty trajectory");
  if (yaw_.num_segments() != position_.num_segments()) {
    throw DimensionError("yaw", "expected " + std::to_string(position_.num_segments()) +
                                    " segments like the position, got " +
                                    std::to_string(yaw_.num_segments()));
  }
  for (int i = 0; i < position_.num_segments(); ++i) {
    if (std::abs(yaw_.duration(i) - position_.duration(i)) >
        1e-12 * std::max(1.0, position_.duration(i))) {
      throw InvalidArgument("yaw", "expected the position's durations; segment " +
                                       std::to_string(i) + " lasts " +
                                       std::to_string(yaw_.duration(i)) + " s instead of " +
                                       std::to_string(position_.duration(i)) + " s");
    }
  }
}

void FlatTrajectory::flat_output(double t, FlatOutput& out) const noexcept {
  if (position_.empty()) {
    out = FlatOutput{};
    return;
  }
  if (!(t > 0.0)) t = 0.0;
  t = std::min(t, total_duration());
  const int i = position_.segment_index(t);
  segment_output(*this, i, t - position_.start_time(i), 1.0, out);
}

Status FlatTrajectory::state(double t, const Vehicle& vehicle, FlatState& out) const noexcept {
  FlatOutput f;
  flat_output(t, f);
  return flat_state(f, vehicle, out);
}

void FlatTrajectory::scale_time(double k) {
  position_.scale_time(k);
  if (!yaw_.empty()) yaw_.scale_time(k);
}

FlatTrajectory::Samples FlatTrajectory::sample(double rate_hz, const Vehicle& vehicle) const {
  check_positive(rate_hz, "rate_hz");
  const double T = total_duration();
  const Index n = static_cast<Index>(std::floor(T * rate_hz + 1e-9)) + 1;
  const bool add_end = std::abs((n - 1) / rate_hz - T) > 1e-12;
  const Index count = n + (add_end ? 1 : 0);
  Samples s;
  s.time.resize(count);
  s.outputs.resize(static_cast<std::size_t>(count));
  s.states.resize(static_cast<std::size_t>(count));
  for (Index k = 0; k < count; ++k) {
    const double t = k < n ? k / rate_hz : T;
    s.time(k) = t;
    flat_output(t, s.outputs[static_cast<std::size_t>(k)]);
    flat_state(s.outputs[static_cast<std::size_t>(k)], vehicle,
               s.states[static_cast<std::size_t>(k)]);
  }
  return s;
}

PiecewisePolynomial1 heading_yaw(const PiecewisePolynomial& position, int order, double min_speed) {
  if (position.empty()) throw InvalidArgument("position", "expected a non-empty trajectory");
  if (order < 1) throw InvalidArgument("order", "expected s >= 1, got " + std::to_string(order));
  const int m = position.num_segments();
  Vector yaw(m + 1);
  std::vector<bool> known(static_cast<std::size_t>(m + 1), false);
  for (int j = 0; j <= m; ++j) {
    const double t = position.start_time(j);
    const Vector3 v = position.evaluate(t, 1);
    Eigen::Vector2d dir(v.x(), v.y());
    if (dir.norm() < min_speed) {
      const Vector3 chord = position.evaluate(position.start_time(std::min(j + 1, m))) -
                            position.evaluate(position.start_time(std::max(j - 1, 0)));
      dir = Eigen::Vector2d(chord.x(), chord.y());
    }
    if (dir.norm() > 1e-9) {
      yaw(j) = std::atan2(dir.y(), dir.x());
      known[static_cast<std::size_t>(j)] = true;
    }
  }
  // Knots without a horizontal direction inherit the previous (or the next) known heading.
  int first = -1;
  for (int j = 0; j <= m && first < 0; ++j)
    if (known[static_cast<std::size_t>(j)]) first = j;
  if (first < 0) {
    yaw.setZero();
  } else {
    for (int j = 0; j < first; ++j) yaw(j) = yaw(first);
    for (int j = first + 1; j <= m; ++j)
      if (!known[static_cast<std::size_t>(j)]) yaw(j) = yaw(j - 1);
  }
  for (int j = 1; j <= m; ++j) yaw(j) = yaw(j - 1) + wrap_pi(yaw(j) - yaw(j - 1));  // unwrap
  return minimum_derivative_trajectory_1d(yaw, position.durations(), order);
}

LimitReport check_limits(const FlatTrajectory& trajectory, const Vehicle& vehicle,
                         int samples_per_segment, double time_scale) noexcept {
  LimitReport rep;
  if (trajectory.position().empty() || samples_per_segment < 2 || !(time_scale > 0.0) ||
      !std::isfinite(time_scale)) {
    rep.status = Status::InvalidInput;
    return rep;
  }
  rep.status = Status::Ok;
  rep.min_thrust = std::numeric_limits<double>::infinity();
  double worst_margin = std::numeric_limits<double>::infinity();
  const auto& p = trajectory.position();
  FlatOutput f;
  FlatState st;
  const int n = samples_per_segment;
  for (int i = 0; i < p.num_segments(); ++i) {
    const double T = p.duration(i);
    for (int j = 0; j < n; ++j) {
      const double tau = T * j / (n - 1);
      segment_output(trajectory, i, tau, time_scale, f);
      const Status s = flat_state(f, vehicle, st);
      ++rep.samples;
      const double t = time_scale * (p.start_time(i) + tau);
      double margin;
      if (s != Status::Ok) {
        if (rep.status == Status::Ok) rep.status = s;
        margin = -1.0;
        rep.min_thrust = std::min(rep.min_thrust, st.thrust);
        rep.max_thrust = std::max(rep.max_thrust, st.thrust);
      } else {
        const double tilt = std::hypot(st.body_rates(0), st.body_rates(1));
        const double speed = f.velocity.norm();
        rep.min_thrust = std::min(rep.min_thrust, st.thrust);
        rep.max_thrust = std::max(rep.max_thrust, st.thrust);
        rep.max_tilt_rate = std::max(rep.max_tilt_rate, tilt);
        rep.max_yaw_rate = std::max(rep.max_yaw_rate, std::abs(st.body_rates(2)));
        rep.max_speed = std::max(rep.max_speed, speed);
        // Margins normalised by the limit, so that different units compare.
        margin = std::min({(st.thrust - vehicle.f_min) / vehicle.f_max,
                           (vehicle.f_max - st.thrust) / vehicle.f_max,
                           (vehicle.omega_max - tilt) / vehicle.omega_max});
        if (vehicle.v_max > 0.0) margin = std::min(margin, (vehicle.v_max - speed) / vehicle.v_max);
      }
      if (margin < worst_margin) {
        worst_margin = margin;
        rep.worst_time = t;
      }
    }
  }
  rep.feasible = rep.status == Status::Ok && worst_margin >= 0.0;
  return rep;
}

TimeScalingResult scale_to_limits(FlatTrajectory& trajectory, const Vehicle& vehicle,
                                  const TimeScalingSettings& settings) {
  vehicle.validate();
  if (trajectory.position().empty()) {
    throw InvalidArgument("trajectory", "expected a non-empty trajectory");
  }
  if (settings.samples_per_segment < 2) {
    throw InvalidArgument("settings.samples_per_segment",
                          "expected >= 2, got " + std::to_string(settings.samples_per_segment));
  }
  if (!(settings.tolerance > 0.0 && settings.tolerance < 1.0)) {
    throw InvalidArgument("settings.tolerance",
                          "expected a value in (0, 1), got " + std::to_string(settings.tolerance));
  }
  const double g = vehicle.gravity.norm();
  if (!(vehicle.f_min < g && g < vehicle.f_max)) {
    throw InfeasibleError("scale_to_limits: hover needs f_min < |g| < f_max, got f_min = " +
                          std::to_string(vehicle.f_min) + ", |g| = " + std::to_string(g) +
                          ", f_max = " + std::to_string(vehicle.f_max) +
                          " m/s^2; no time scaling can satisfy the thrust limits");
  }
  const int N = settings.samples_per_segment;
  auto feasible = [&](double k) { return check_limits(trajectory, vehicle, N, k).feasible; };
  TimeScalingResult res;
  double k_lo = 0.0, k_hi = 1.0;
  if (feasible(1.0)) {
    if (!settings.allow_speed_up) {
      res.status = Status::Ok;
      res.report = check_limits(trajectory, vehicle, N, 1.0);
      return res;
    }
    double k = 0.5;
    bool found = false;
    for (int i = 0; i < settings.max_doublings; ++i, k *= 0.5) {
      if (!feasible(k)) {
        k_lo = k;
        found = true;
        break;
      }
      k_hi = k;
    }
    if (!found) {  // feasible at every tried speed (e.g. a trajectory that does not move)
      res.status = Status::Ok;
      res.report = check_limits(trajectory, vehicle, N, 1.0);
      return res;
    }
  } else {
    k_lo = 1.0;
    double k = 2.0;
    bool found = false;
    for (int i = 0; i < settings.max_doublings; ++i, k *= 2.0) {
      if (feasible(k)) {
        k_hi = k;
        found = true;
        break;
      }
      k_lo = k;
    }
    if (!found) {
      res.status = Status::PrimalInfeasible;
      res.report = check_limits(trajectory, vehicle, N, 1.0);
      return res;
    }
  }
  while (k_hi - k_lo > settings.tolerance * k_hi) {
    const double mid = 0.5 * (k_lo + k_hi);
    (feasible(mid) ? k_hi : k_lo) = mid;
  }
  trajectory.scale_time(k_hi);
  res.factor = k_hi;
  res.report = check_limits(trajectory, vehicle, N, 1.0);
  if (!res.report.feasible) {
    // The scaled coefficients round differently from the virtual scaling used in the search;
    // at a margin of exactly zero that can flip a sample. One more tolerance step fixes it.
    const double extra = 1.0 + settings.tolerance;
    trajectory.scale_time(extra);
    res.factor *= extra;
    res.report = check_limits(trajectory, vehicle, N, 1.0);
  }
  res.status = res.report.feasible ? Status::Ok : Status::NumericalFailure;
  return res;
}

}  // namespace trackmpc::multicopter
