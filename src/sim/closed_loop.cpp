#include "trackmpc/sim/closed_loop.hpp"

#include <limits>

#include "trackmpc/core/error.hpp"
#include "trackmpc/core/timer.hpp"

namespace trackmpc::sim {

ClosedLoop::ClosedLoop(PlantFns plant, ControlFn control, ReferenceFn reference,
                       EstimateFn estimate, Index nx_hat, Index nd)
    : plant_(std::move(plant)),
      control_(std::move(control)),
      reference_(std::move(reference)),
      estimate_(std::move(estimate)),
      nx_hat_(nx_hat),
      nd_(nd) {
  if (!plant_.state || !plant_.measure || !plant_.step) {
    throw InvalidArgument("plant", "expected the state, measure and step callables");
  }
  if (plant_.nx < 1 || plant_.nu < 1 || plant_.ny < 1) {
    throw InvalidArgument("plant", "expected nx, nu, ny >= 1");
  }
  if (!control_) throw InvalidArgument("control", "expected a controller callable");
  if (!reference_) throw InvalidArgument("reference", "expected a reference callable");
  if (!estimate_ && (nx_hat_ != 0 || nd_ != 0)) {
    throw InvalidArgument("nx_hat", "expected 0 (and nd = 0) without an estimator");
  }
  if (estimate_ && (nx_hat_ < 1 || nd_ < 0)) {
    throw InvalidArgument("nx_hat", "expected nx_hat >= 1 and nd >= 0 with an estimator");
  }
  x_ = Vector::Zero(plant_.nx);
  y_ = Vector::Zero(plant_.ny);
  u_ = Vector::Zero(plant_.nu);
  u_prev_ = Vector::Zero(plant_.nu);
  r_ = Vector::Zero(plant_.ny);
  x_hat_ = Vector::Zero(estimate_ ? nx_hat_ : plant_.nx);
  d_hat_ = Vector::Zero(nd_);
  info_.y_artificial = Vector::Zero(plant_.ny);
}

Trace ClosedLoop::run(Index steps, double sample_time, const ProgressFn& progress) {
  if (steps < 1) throw InvalidArgument("steps", "expected >= 1, got " + std::to_string(steps));
  Trace trace(steps, plant_.nx, plant_.nu, plant_.ny, estimate_ ? nx_hat_ : 0, nd_);
  run(steps, sample_time, trace, progress);
  return trace;
}

void ClosedLoop::run(Index steps, double sample_time, Trace& trace, const ProgressFn& progress) {
  if (steps < 1) throw InvalidArgument("steps", "expected >= 1, got " + std::to_string(steps));
  if (!(sample_time > 0)) throw InvalidArgument("sample_time", "expected a positive number");
  if (trace.capacity() < steps || trace.nx() != plant_.nx || trace.nu() != plant_.nu ||
      trace.ny() != plant_.ny || trace.nx_hat() != (estimate_ ? nx_hat_ : 0) || trace.nd() != nd_) {
    throw InvalidArgument(
        "trace", "expected a trace sized for this loop and " + std::to_string(steps) + " samples");
  }
  trace.rows = 0;
  u_prev_.setZero();
  for (Index k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * sample_time;
    reference_(t, r_);
    plant_.state(x_);
    plant_.measure(y_);
    Status est = Status::Ok;
    if (estimate_) est = estimate_(y_, u_prev_, x_hat_, d_hat_);
    info_.y_artificial = r_;
    info_.cost = std::numeric_limits<double>::quiet_NaN();
    info_.iterations = 0;
    Stopwatch watch;
    Status st = control_(estimate_ ? x_hat_ : x_, d_hat_, r_, u_, info_);
    const double us = watch.elapsed_us();
    if (!is_success(est)) st = est;  // an estimator failure taints the sample
    trace.time(k) = t;
    trace.x.row(k) = x_.transpose();
    trace.u.row(k) = u_.transpose();
    trace.y.row(k) = y_.transpose();
    trace.r.row(k) = r_.transpose();
    trace.r_a.row(k) = info_.y_artificial.transpose();
    if (estimate_) {
      trace.x_hat.row(k) = x_hat_.transpose();
      trace.d_hat.row(k) = d_hat_.transpose();
    }
    trace.status[static_cast<std::size_t>(k)] = st;
    trace.cost(k) = info_.cost;
    trace.solve_time_us(k) = us;
    trace.rows = k + 1;
    plant_.step(u_);
    u_prev_ = u_;
    if (progress) progress(k + 1, steps);
  }
}

}  // namespace trackmpc::sim
