#include "trackmpc/multicopter/time_allocation.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "trackmpc/core/error.hpp"
#include "trackmpc/core/timer.hpp"

namespace trackmpc::multicopter {

double time_from_tau(double tau) noexcept {
  return tau > 0.0 ? (0.5 * tau + 1.0) * tau + 1.0 : 1.0 / ((0.5 * tau - 1.0) * tau + 1.0);
}

double time_from_tau_derivative(double tau) noexcept {
  if (tau > 0.0) return tau + 1.0;
  const double den = (0.5 * tau - 1.0) * tau + 1.0;
  return (1.0 - tau) / (den * den);
}

double tau_from_time(double T) noexcept {
  // ½τ² + τ + 1 = T (T ≥ 1), ½τ² − τ + 1 = 1/T (T < 1), taking the root on the right side of 0.
  return T >= 1.0 ? std::sqrt(2.0 * T - 1.0) - 1.0 : 1.0 - std::sqrt(2.0 / T - 1.0);
}

TimeAllocator::TimeAllocator(int order, int num_segments, const TimeAllocationSettings& settings)
    : settings_(settings), m_(num_segments), solver_(order, num_segments) {
  if (!std::isfinite(settings.time_weight) || settings.time_weight < 0.0) {
    throw InvalidArgument("settings.time_weight", "expected a finite value >= 0, got " +
                                                      std::to_string(settings.time_weight));
  }
  if (settings.max_iterations < 0) {
    throw InvalidArgument("settings.max_iterations",
                          "expected >= 0, got " + std::to_string(settings.max_iterations));
  }
  if (settings.memory < 1) {
    throw InvalidArgument("settings.memory",
                          "expected >= 1 correction pairs, got " + std::to_string(settings.memory));
  }
  if (!(settings.gradient_tolerance >= 0.0) || !(settings.armijo > 0.0 && settings.armijo < 1.0) ||
      settings.max_line_search < 1) {
    throw InvalidArgument("settings",
                          "expected gradient_tolerance >= 0, 0 < armijo < 1 and "
                          "max_line_search >= 1");
  }
  rest_ = EndDerivatives::Zero(3, order - 1);
  durations_ = Vector::Ones(m_);
  grad_T_ = tau_ = grad_ = trial_tau_ = trial_grad_ = direction_ = Vector::Zero(m_);
  alpha_ = rho_ = Vector::Zero(settings.memory);
  S_ = Y_ = Matrix::Zero(m_, settings.memory);
  grad_q_ = Points::Zero(3, m_ + 1);
}

bool TimeAllocator::evaluate(const Eigen::Ref<const Points>& q,
                             const Eigen::Ref<const EndDerivatives>& head,
                             const Eigen::Ref<const EndDerivatives>& tail, const Vector& tau,
                             double& value, Vector& grad_tau) noexcept {
  ++evaluations_;
  for (int i = 0; i < m_; ++i) durations_(i) = time_from_tau(tau(i));
  if (solver_.solve(q, durations_, head, tail) != Status::Ok) return false;
  if (solver_.gradient(grad_T_, grad_q_) != Status::Ok) return false;
  value = solver_.energy() + settings_.time_weight * durations_.sum();
  for (int i = 0; i < m_; ++i) {
    grad_tau(i) = (grad_T_(i) + settings_.time_weight) * time_from_tau_derivative(tau(i));
  }
  return std::isfinite(value) && grad_tau.allFinite();
}

Status TimeAllocator::objective(const Eigen::Ref<const Points>& waypoints, VectorCRef durations,
                                double& value, VectorRef gradient) noexcept {
  if (gradient.size() != m_) return Status::InvalidInput;
  const Status st = solver_.solve(waypoints, durations);
  if (st != Status::Ok) return st;
  const Status sg = solver_.gradient(grad_T_, grad_q_);
  if (sg != Status::Ok) return sg;
  value = solver_.energy() + settings_.time_weight * durations.sum();
  gradient = grad_T_.array() + settings_.time_weight;
  return Status::Ok;
}

TimeAllocationResult TimeAllocator::optimize(const Eigen::Ref<const Points>& waypoints,
                                             VectorCRef initial_durations) noexcept {
  return optimize(waypoints, initial_durations, rest_, rest_);
}

double TimeAllocator::lbfgs_direction(int& stored, int newest, double gnorm) noexcept {
  const int mem = settings_.memory;
  // Two-loop recursion: direction = −H ∇K.
  direction_ = grad_;
  for (int k = 0; k < stored; ++k) {
    const int idx = (newest - k + mem) % mem;
    alpha_(idx) = rho_(idx) * S_.col(idx).dot(direction_);
    direction_.noalias() -= alpha_(idx) * Y_.col(idx);
  }
  if (stored > 0) {
    direction_ *= S_.col(newest).dot(Y_.col(newest)) / Y_.col(newest).squaredNorm();
  } else {
    direction_ /= std::max(1.0, gnorm);  // first step: at most 1 in τ per segment
  }
  for (int k = stored - 1; k >= 0; --k) {
    const int idx = (newest - k + mem) % mem;
    const double beta = rho_(idx) * Y_.col(idx).dot(direction_);
    direction_.noalias() += (alpha_(idx) - beta) * S_.col(idx);
  }
  direction_ = -direction_;
  double slope = grad_.dot(direction_);
  if (!(slope < 0.0)) {  // not a descent direction: restart from steepest descent
    stored = 0;
    direction_ = -grad_ / std::max(1.0, gnorm);
    slope = grad_.dot(direction_);
  }
  return slope;
}

void TimeAllocator::lbfgs_store(int& stored, int& newest) noexcept {
  const int mem = settings_.memory;
  const int previous = newest;
  newest = (newest + 1) % mem;
  S_.col(newest) = trial_tau_ - tau_;
  Y_.col(newest) = trial_grad_ - grad_;
  const double sy = S_.col(newest).dot(Y_.col(newest));
  if (sy > 1e-12 * S_.col(newest).norm() * Y_.col(newest).norm()) {
    rho_(newest) = 1.0 / sy;
    stored = std::min(stored + 1, mem);
  } else {
    newest = previous;  // skip a pair without positive curvature
  }
}

TimeAllocationResult TimeAllocator::optimize(
    const Eigen::Ref<const Points>& waypoints, VectorCRef initial_durations,
    const Eigen::Ref<const EndDerivatives>& head,
    const Eigen::Ref<const EndDerivatives>& tail) noexcept {
  Stopwatch watch;
  TimeAllocationResult res;
  evaluations_ = 0;
  if (initial_durations.size() != m_) {
    res.status = Status::InvalidInput;
    return res;
  }
  for (int i = 0; i < m_; ++i) {
    const double T = initial_durations(i);
    if (!std::isfinite(T) || !(T > 0.0)) {
      res.status = Status::InvalidInput;
      return res;
    }
    tau_(i) = tau_from_time(T);
  }
  double K = 0.0;
  if (!evaluate(waypoints, head, tail, tau_, K, grad_)) {
    res.status = waypoints.allFinite() ? Status::NumericalFailure : Status::InvalidInput;
    return res;
  }
  res.initial_objective = K;
  int stored = 0, newest = -1;
  res.status = Status::MaxIterations;
  int it = 0, stalls = 0;
  for (; it < settings_.max_iterations; ++it) {
    const double gnorm = grad_.cwiseAbs().maxCoeff();
    if (gnorm <= settings_.gradient_tolerance * (1.0 + std::abs(K))) {
      res.status = Status::Optimal;
      break;
    }
    const double slope = lbfgs_direction(stored, newest, gnorm);
    // Armijo backtracking.
    double step = 1.0, K_trial = K;
    bool accepted = false;
    for (int ls = 0; ls < settings_.max_line_search; ++ls) {
      trial_tau_ = tau_ + step * direction_;
      if (evaluate(waypoints, head, tail, trial_tau_, K_trial, trial_grad_) &&
          K_trial <= K + settings_.armijo * step * slope) {
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    if (!accepted) {
      // No decrease along a descent direction: K is stationary to double precision.
      res.status = gnorm <= 1e-5 * (1.0 + std::abs(K)) ? Status::Optimal : Status::NumericalFailure;
      break;
    }
    lbfgs_store(stored, newest);
    tau_ = trial_tau_;
    grad_ = trial_grad_;
    // Progress below the rounding of K (≈ machine epsilon · |K|) twice in a row: K is
    // stationary to double precision, though the gradient may be above its tolerance (the
    // attainable gradient is about √(ε·|K|·curvature)).
    const double decrease = K - K_trial;
    K = K_trial;
    stalls =
        decrease <= 8.0 * std::numeric_limits<double>::epsilon() * std::abs(K) ? stalls + 1 : 0;
    if (stalls >= 2) {
      res.status = grad_.cwiseAbs().maxCoeff() <= 1e-5 * (1.0 + std::abs(K))
                       ? Status::Optimal
                       : Status::NumericalFailure;
      ++it;
      break;
    }
  }
  // Leave the solver holding the solution at the final durations.
  if (!evaluate(waypoints, head, tail, tau_, K, grad_)) {
    res.status = Status::NumericalFailure;
  }
  res.iterations = it;
  res.evaluations = evaluations_;
  res.objective = K;
  res.energy = solver_.energy();
  res.total_time = durations_.sum();
  res.gradient_norm = grad_.cwiseAbs().maxCoeff();
  res.solve_time_us = watch.elapsed_us();
  return res;
}

}  // namespace trackmpc::multicopter
