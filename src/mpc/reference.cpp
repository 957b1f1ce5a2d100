#include "trackmpc/mpc/reference.hpp"

#include <algorithm>
#include <cmath>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::mpc {

const char* to_string(Reference::Kind kind) noexcept {
  switch (kind) {
    case Reference::Kind::Constant: return "constant";
    case Reference::Kind::Piecewise: return "piecewise_constant";
    case Reference::Kind::Ramp: return "ramp";
    case Reference::Kind::Sine: return "sine";
    case Reference::Kind::Sampled: return "sampled";
  }
  return "unknown";
}

namespace {
void check_value(const Vector& v, Index size, const std::string& name) {
  if (v.size() < 1) throw InvalidArgument(name, "expected a non-empty vector");
  check_size(v, size, name);
  check_finite(v, name);
}
void check_time(double t, const char* name) {
  if (!std::isfinite(t))
    throw InvalidArgument(name, "expected a finite time, got " + std::to_string(t));
}
}  // namespace

Reference Reference::constant(Vector value) {
  check_value(value, value.size(), "value");
  Reference r;
  r.kind_ = Kind::Constant;
  r.size_ = value.size();
  r.times_ = {0.0};
  r.values_ = {std::move(value)};
  return r;
}

Reference Reference::piecewise(std::vector<double> times, std::vector<Vector> values) {
  if (times.empty() || times.size() != values.size()) {
    throw InvalidArgument("times", "expected one time per value and at least one, got " +
                                       std::to_string(times.size()) + " times and " +
                                       std::to_string(values.size()) + " values");
  }
  for (std::size_t i = 0; i < times.size(); ++i) {
    check_time(times[i], "times");
    if (i > 0 && !(times[i] > times[i - 1])) {
      throw InvalidArgument("times", "expected strictly increasing times, got " +
                                         std::to_string(times[i - 1]) + " then " +
                                         std::to_string(times[i]));
    }
    check_value(values[i], values[0].size(), "values[" + std::to_string(i) + "]");
  }
  Reference r;
  r.kind_ = Kind::Piecewise;
  r.size_ = values[0].size();
  r.times_ = std::move(times);
  r.values_ = std::move(values);
  return r;
}

Reference Reference::ramp(Vector initial, Vector slope, double start) {
  check_value(initial, initial.size(), "initial");
  check_value(slope, initial.size(), "slope");
  check_time(start, "start");
  Reference r;
  r.kind_ = Kind::Ramp;
  r.size_ = initial.size();
  r.a_ = std::move(initial);
  r.b_ = std::move(slope);
  r.t0_ = start;
  return r;
}

Reference Reference::sine(Vector offset, Vector amplitude, double period, double phase) {
  check_value(offset, offset.size(), "offset");
  check_value(amplitude, offset.size(), "amplitude");
  if (!(period > 0.0) || !std::isfinite(period)) {
    throw InvalidArgument("period", "expected a finite period > 0, got " + std::to_string(period));
  }
  check_time(phase, "phase");
  Reference r;
  r.kind_ = Kind::Sine;
  r.size_ = offset.size();
  r.a_ = std::move(offset);
  r.b_ = std::move(amplitude);
  r.period_ = period;
  r.phase_ = phase;
  return r;
}

Reference Reference::sampled(Matrix samples, double dt, double t0, bool periodic) {
  if (samples.rows() < 1 || samples.cols() < 1) {
    throw InvalidArgument("samples", "expected p x K samples with p, K >= 1, got " +
                                         std::to_string(samples.rows()) + " x " +
                                         std::to_string(samples.cols()));
  }
  if (!samples.allFinite()) throw InvalidArgument("samples", "expected finite entries");
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw InvalidArgument("dt", "expected a finite sample time > 0, got " + std::to_string(dt));
  }
  check_time(t0, "t0");
  Reference r;
  r.kind_ = Kind::Sampled;
  r.size_ = samples.rows();
  r.samples_ = std::move(samples);
  r.dt_ = dt;
  r.t0_ = t0;
  r.periodic_ = periodic;
  return r;
}

std::size_t Reference::segment(double t) const noexcept {
  if (times_.empty()) return 0;
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  if (it == times_.begin()) return 0;
  return static_cast<std::size_t>(it - times_.begin()) - 1;
}

std::vector<Vector> Reference::distinct_values() const {
  std::vector<Vector> out;
  for (const Vector& v : values_) {
    if (std::none_of(out.begin(), out.end(), [&](const Vector& w) { return w == v; })) {
      out.push_back(v);
    }
  }
  return out;
}

Status Reference::value(double t, VectorRef r) const noexcept {
  if (r.size() != size_ || size_ == 0 || !std::isfinite(t)) return Status::InvalidInput;
  switch (kind_) {
    case Kind::Constant:
    case Kind::Piecewise: r = values_[segment(t)]; break;
    case Kind::Ramp: r = a_ + b_ * std::max(0.0, t - t0_); break;
    case Kind::Sine: {
      constexpr double kTwoPi = 6.283185307179586476925286766559;
      r = a_ + b_ * std::sin(kTwoPi * t / period_ + phase_);
      break;
    }
    case Kind::Sampled: sampled_value(t, r); break;
  }
  return Status::Ok;
}

void Reference::sampled_value(double t, VectorRef r) const noexcept {
  const Index K = samples_.cols();
  const auto Kd = static_cast<double>(K);
  double s = (t - t0_) / dt_;  // position in samples
  if (periodic_) {
    s = std::fmod(s, Kd);
    if (s < 0.0) s += Kd;
    if (!(s < Kd)) s = 0.0;  // a tiny negative s rounds to K after the wrap
  }
  if (!(s > 0.0)) {
    r = samples_.col(0);
    return;
  }
  const double fl = std::floor(s);
  if (!periodic_ && fl >= Kd - 1.0) {  // compared as doubles: no overflow for a huge t
    r = samples_.col(K - 1);
    return;
  }
  const auto j = static_cast<Index>(fl);
  const double w = s - fl;
  const Index j1 = (j + 1) % K;  // periodic: the last sample interpolates towards the first
  r = (1.0 - w) * samples_.col(j) + w * samples_.col(j1);
}

Status Reference::window(double t, double dt, MatrixRef window) const noexcept {
  if (window.rows() != size_ || size_ == 0 || !std::isfinite(t) || !std::isfinite(dt)) {
    return Status::InvalidInput;
  }
  for (Index j = 0; j < window.cols(); ++j) {
    if (value(t + static_cast<double>(j) * dt, window.col(j)) != Status::Ok) {
      return Status::InvalidInput;
    }
  }
  return Status::Ok;
}

}  // namespace trackmpc::mpc
