#include "trackmpc/multicopter/replanning_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "trackmpc/core/error.hpp"
#include "trackmpc/multicopter/feasibility.hpp"

namespace trackmpc::multicopter {
namespace {

// Bounds the allocation of the sample table (15 doubles a row: 1.2 GB at this cap).
constexpr double kMaxSamples = 1e7;

void check_loop(bool ok, const char* name, const std::string& what) {
  if (!ok) throw InvalidArgument(std::string("ReplanningLoopSettings.") + name, what);
}

}  // namespace

ReplanningLoop::ReplanningLoop(Replanner& planner, const Vector3& p0, const Vector3& v0,
                               const Vector3& a0, const ReplanningLoopSettings& settings)
    : planner_(planner),
      settings_(settings),
      gravity_(planner.checker().vehicle().gravity),
      p_(p0),
      v_(v0),
      a_(a0) {
  const auto& s = settings;
  check_loop(std::isfinite(s.period) && s.period > 0.0, "period",
             "expected a finite time > 0 s, got " + std::to_string(s.period));
  check_loop(std::isfinite(s.duration) && s.duration > 0.0, "duration",
             "expected a finite time > 0 s, got " + std::to_string(s.duration));
  check_loop(std::isfinite(s.sample_time) && s.sample_time >= 0.0, "sample_time",
             "expected a finite time >= 0 s (0: one sample per period), got " +
                 std::to_string(s.sample_time));
  if (!p0.allFinite() || !v0.allFinite() || !a0.allFinite()) {
    throw InvalidArgument("start", "expected a finite position, velocity and acceleration");
  }
  if (settings_.sample_time == 0.0) settings_.sample_time = s.period;
  // Whole periods, at least one: a duration shorter than a period (even 1e-12 s) flies one.
  const double calls = std::max(1.0, std::ceil(s.duration / s.period - 1e-9));
  const double per = std::max(1.0, std::round(s.period / settings_.sample_time));
  check_loop(calls * per + 1 <= kMaxSamples, "duration",
             "expected at most 1e7 samples (duration / period × period / sample_time), got " +
                 std::to_string(calls * per + 1));
  calls_ = static_cast<Index>(calls);
  per_period_ = static_cast<Index>(per);
  samples_ = Matrix::Zero(calls_ * per_period_ + 1, kColumns);
  planner_.reset();
}

Status ReplanningLoop::step(const Goal& goal) noexcept {
  if (done_ >= calls_) return Status::Ok;
  const double t0 = static_cast<double>(done_) * settings_.period;
  planner_.plan(p_, v_, a_, goal, t0, result_);
  switch (result_.fallback) {
    case ReplanFallbackUsed::None: ++fresh_; break;
    case ReplanFallbackUsed::LastFeasible: ++kept_; break;
    case ReplanFallbackUsed::EmergencyStop: ++stops_; break;
  }
  if (!result_.flyable) ++not_flyable_;
  const MotionPrimitive& prim = result_.primitive;
  const Index row0 = done_ * per_period_;
  if (prim.valid()) {
    for (Index i = 0; i < per_period_; ++i) {
      const double tau = static_cast<double>(i) * settings_.sample_time;
      record(row0 + i, t0 + tau, prim, std::min(prim.duration(), tau));
    }
    const double tau = std::min(prim.duration(), settings_.period);
    p_ = prim.position(tau);
    v_ = prim.velocity(tau);
    a_ = prim.acceleration(tau);
  } else {
    // Nothing to fly (only a non-finite state gives this; the constructor excludes it).
    for (Index i = 0; i < per_period_; ++i) {
      samples_.row(row0 + i).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  ++done_;
  t_ = static_cast<double>(done_) * settings_.period;
  if (done_ == calls_) {
    // The final state, with zero jerk (so zero rate).
    const Index last = calls_ * per_period_;
    samples_(last, 0) = t_;
    samples_.block<1, 3>(last, 1) = p_.transpose();
    samples_.block<1, 3>(last, 4) = v_.transpose();
    samples_.block<1, 3>(last, 7) = a_.transpose();
    samples_.block<1, 3>(last, 10).setZero();
    const double f = (a_ - gravity_).norm();
    samples_(last, 13) = f;
    samples_(last, 14) = f > 0 ? 0.0 : std::numeric_limits<double>::infinity();
  }
  return Status::Working;
}

void ReplanningLoop::record(Index row, double t, const MotionPrimitive& primitive,
                            double tau) noexcept {
  const Vector3 p = primitive.position(tau), v = primitive.velocity(tau),
                a = primitive.acceleration(tau), j = primitive.jerk(tau);
  double f = 0.0, rate = 0.0;
  thrust_and_rate(primitive, gravity_, tau, f, rate);
  set_sample_row(samples_, row, t, p, v, a, j, f, rate);
}

void set_sample_row(Matrix& table, Index row, double t, const Vector3& p, const Vector3& v,
                    const Vector3& a, const Vector3& j, double f, double rate) noexcept {
  table(row, 0) = t;
  table.block<1, 3>(row, 1) = p.transpose();
  table.block<1, 3>(row, 4) = v.transpose();
  table.block<1, 3>(row, 7) = a.transpose();
  table.block<1, 3>(row, 10) = j.transpose();
  table(row, 13) = f;
  table(row, 14) = rate;
}

}  // namespace trackmpc::multicopter
