#include "trackmpc/sim/flight_reference.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::sim {

namespace {

Index sample_count(double duration, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw InvalidArgument("dt", "expected a finite sample time > 0 s, got " + std::to_string(dt));
  }
  if (!(duration > 0.0) || !std::isfinite(duration)) {
    throw InvalidArgument("trajectory",
                          "expected a finite duration > 0 s, got " + std::to_string(duration));
  }
  const double count = std::floor(duration / dt + 1e-9) + 1.0;
  if (count > 1e7) {
    throw InvalidArgument("dt", "duration / dt = " + std::to_string(count) +
                                    " samples: expected at most 1e7 (would need " +
                                    std::to_string(count * 72.0 / 1e6) + " MB)");
  }
  return static_cast<Index>(count) + 1;  // one sample past the end holds the final state
}

mpc::Reference finish(Matrix samples, double dt) {
  if (!samples.allFinite()) {
    throw InvalidArgument("trajectory", "the sampled (p, v, a) contain NaN or Inf");
  }
  return mpc::Reference::sampled(std::move(samples), dt);
}

}  // namespace

mpc::Reference flat_reference(const multicopter::PiecewisePolynomial& position, double dt,
                              double duration) {
  if (position.empty()) throw InvalidArgument("trajectory", "expected a non-empty trajectory");
  const double T = duration > 0.0 ? duration : position.total_duration();
  const Index K = sample_count(T, dt);
  Matrix samples(9, K);
  for (Index k = 0; k < K; ++k) {
    const double t = std::min(static_cast<double>(k) * dt, position.total_duration());
    samples.col(k).segment<3>(0) = position.evaluate(t, 0);
    samples.col(k).segment<3>(3) = position.evaluate(t, 1);
    samples.col(k).segment<3>(6) = position.evaluate(t, 2);
  }
  // Beyond the trajectory's end the vehicle holds its final position at rest.
  for (Index k = 0; k < K; ++k) {
    if (static_cast<double>(k) * dt > position.total_duration()) {
      samples.col(k).segment<6>(3).setZero();
    }
  }
  return finish(std::move(samples), dt);
}

mpc::Reference flat_reference(const multicopter::JerkLimitedTrajectory& move, double dt) {
  if (!move.valid()) throw InvalidArgument("trajectory", "expected a planned (valid) move");
  const Index K = sample_count(std::max(move.duration(), dt), dt);
  Matrix samples(9, K);
  Vector3 p, v, a, j;
  for (Index k = 0; k < K; ++k) {
    const double t = std::min(static_cast<double>(k) * dt, move.duration());
    move.evaluate(t, p, v, a, j);
    samples.col(k) << p, v, a;
  }
  return finish(std::move(samples), dt);
}

namespace {

// Samples (p, v, a[, j]) = state(t) every dt over [0, duration] (clamped) into a reference.
template <class State>
mpc::Reference sample_plan(double duration, double dt, State state) {
  const Index K = sample_count(std::max(duration, dt), dt);
  Matrix samples(9, K);
  Vector3 p, v, a, j;
  for (Index k = 0; k < K; ++k) {
    const double t = std::min(static_cast<double>(k) * dt, duration);
    state(t, p, v, a, j);
    samples.col(k).segment<3>(0) = p;
    samples.col(k).segment<3>(3) = v;
    samples.col(k).segment<3>(6) = a;
  }
  return finish(std::move(samples), dt);
}

}  // namespace

mpc::Reference flat_reference(const multicopter::StateTrajectory& move, double dt) {
  if (!move.valid()) throw InvalidArgument("trajectory", "expected a planned (valid) motion");
  return sample_plan(move.duration(), dt,
                     [&](double t, Vector3& p, Vector3& v, Vector3& a, Vector3& j) {
                       move.evaluate(t, p, v, a, j);
                     });
}

mpc::Reference flat_reference(const multicopter::MotionPrimitive& primitive, double dt) {
  if (!primitive.valid()) {
    throw InvalidArgument("trajectory", "expected a generated (valid) motion primitive");
  }
  return sample_plan(primitive.duration(), dt,
                     [&](double t, Vector3& p, Vector3& v, Vector3& a, Vector3&) {
                       p = primitive.position(t);
                       v = primitive.velocity(t);
                       a = primitive.acceleration(t);
                     });
}

MovingGoal MovingGoal::circle(const Vector3& centre, double radius, double rate, double phase) {
  if (!centre.allFinite() || !std::isfinite(radius) || radius < 0.0 || !std::isfinite(rate) ||
      !std::isfinite(phase)) {
    throw InvalidArgument("goal", "a circle needs a finite centre, radius >= 0, rate and phase");
  }
  MovingGoal g;
  g.position = [=](double t) {
    return Vector3(centre +
                   radius * Vector3(std::cos(rate * t + phase), std::sin(rate * t + phase), 0.0));
  };
  g.velocity = [=](double t) {
    return Vector3(radius * rate *
                   Vector3(-std::sin(rate * t + phase), std::cos(rate * t + phase), 0.0));
  };
  return g;
}

MovingGoal MovingGoal::line(const Vector3& p0, const Vector3& v) {
  if (!p0.allFinite() || !v.allFinite()) {
    throw InvalidArgument("goal", "a line needs a finite start and velocity");
  }
  MovingGoal g;
  g.position = [=](double t) { return Vector3(p0 + v * t); };
  g.velocity = [=](double) { return v; };
  return g;
}

MovingGoal MovingGoal::random_jumps(const Vector3& centre, const Vector3& half_size, double period,
                                    int jumps, std::uint64_t seed) {
  if (!centre.allFinite() || !half_size.allFinite() || (half_size.array() < 0.0).any()) {
    throw InvalidArgument("goal", "random jumps need a finite centre and half sizes >= 0");
  }
  if (!(period > 0.0) || !std::isfinite(period) || jumps < 1 || jumps > 1000000) {
    throw InvalidArgument("goal", "random jumps need a finite period > 0 and 1..1e6 jumps");
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  auto points = std::make_shared<std::vector<Vector3>>();
  for (int i = 0; i < jumps; ++i) {
    points->push_back(centre + Vector3(unit(rng), unit(rng), unit(rng)).cwiseProduct(half_size));
  }
  MovingGoal g;
  g.position = [points, period](double t) {
    const double k = std::floor(std::max(t, 0.0) / period);
    const auto i = static_cast<std::size_t>(std::min(k, double(points->size() - 1)));
    return (*points)[i];
  };
  g.velocity = [](double) { return Vector3(Vector3::Zero()); };
  return g;
}

ReplanningReference::ReplanningReference(multicopter::Replanner& replanner, MovingGoal goal,
                                         const Vector3& p0,
                                         const ReplanningReferenceSettings& settings)
    : replanner_(&replanner), goal_(std::move(goal)), p0_(p0), settings_(settings) {
  if (!goal_.position || !goal_.velocity) {
    throw InvalidArgument("goal", "expected both goal.position and goal.velocity");
  }
  if (!p0.allFinite()) throw InvalidArgument("p0", "expected a finite start position");
  if (!(settings.period > 0.0) || !std::isfinite(settings.period)) {
    throw InvalidArgument("settings.period", "expected a finite replanning period > 0 s, got " +
                                                 std::to_string(settings.period));
  }
}

void ReplanningReference::reset() noexcept {
  have_plan_ = false;
  next_replan_ = 0.0;
  plan_start_ = 0.0;
  replans_ = fallbacks_ = unflyable_ = 0;
  replanner_->reset();
}

Status ReplanningReference::replan(double t, const VectorCRef& x) noexcept {
  Vector3 p = p0_, v = Vector3::Zero(), a = Vector3::Zero();
  if (have_plan_ && !settings_.from_estimate) {
    const double T = plan_.duration(), tau = t - plan_start_;
    const Vector3 v_end = plan_.velocity(T);
    p = tau < T ? plan_.position(tau) : Vector3(plan_.position(T) + v_end * (tau - T));
    v = tau < T ? plan_.velocity(tau) : v_end;
    a = tau < T ? plan_.acceleration(tau) : Vector3::Zero();
  } else if (have_plan_ || x.size() == 9) {
    if (x.size() != 9 || !all_finite(x)) return Status::InvalidInput;
    p = x.segment<3>(0);
    v = x.segment<3>(3);
    a = x.segment<3>(6);
  }
  const Vector3 gp = goal_.position(t), gv = goal_.velocity(t);
  const multicopter::Goal goal = settings_.intercept ? multicopter::Goal::moving_point(gp, gv)
                                                     : multicopter::Goal::point(gp, gv);
  const Status s = replanner_->plan(p, v, a, goal, t, result_);
  ++replans_;
  if (result_.fallback != multicopter::ReplanFallbackUsed::None) ++fallbacks_;
  if (!result_.flyable) ++unflyable_;
  if (!result_.primitive.valid()) return is_success(s) ? Status::NumericalFailure : s;
  plan_ = result_.primitive;
  plan_start_ = t;
  have_plan_ = true;
  return Status::Ok;
}

Status ReplanningReference::window(double t, double dt, const VectorCRef& x,
                                   MatrixRef window) noexcept {
  if (window.rows() != 9 || !std::isfinite(t) || !(dt > 0.0)) return Status::InvalidInput;
  Status status = Status::Ok;
  if (!have_plan_ || t >= next_replan_ - 1e-12) {
    status = replan(t, x);
    next_replan_ = t + settings_.period;
  }
  if (!have_plan_) {
    window.setZero();
    for (Index j = 0; j < window.cols(); ++j) window.col(j).head<3>() = p0_;
    return status;
  }
  const double T = plan_.duration();
  for (Index j = 0; j < window.cols(); ++j) {
    const double tau = t + static_cast<double>(j) * dt - plan_start_;
    if (tau < T) {
      window.col(j).segment<3>(0) = plan_.position(tau);
      window.col(j).segment<3>(3) = plan_.velocity(tau);
      window.col(j).segment<3>(6) = plan_.acceleration(tau);
    } else {  // after its end: on at the final velocity (the goal's, when intercepting)
      const Vector3 v_end = plan_.velocity(T);
      window.col(j).segment<3>(0) = plan_.position(T) + v_end * (tau - T);
      window.col(j).segment<3>(3) = v_end;
      window.col(j).segment<3>(6).setZero();
    }
  }
  return status;
}

}  // namespace trackmpc::sim
