#include "trackmpc/mpc/reference.hpp"

#include <algorithm>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::mpc {

ReferenceSchedule::ReferenceSchedule(std::vector<Index> starts, std::vector<Vector> values)
    : starts_(std::move(starts)), values_(std::move(values)) {
  if (starts_.empty() || starts_.size() != values_.size()) {
    throw InvalidArgument("starts", "expected one start per value and at least one segment, got " +
                                        std::to_string(starts_.size()) + " starts and " +
                                        std::to_string(values_.size()) + " values");
  }
  if (starts_[0] != 0) throw InvalidArgument("starts", "the first segment must start at k = 0");
  for (std::size_t i = 1; i < starts_.size(); ++i) {
    if (starts_[i] <= starts_[i - 1]) {
      throw InvalidArgument("starts", "expected strictly increasing start steps");
    }
  }
  for (std::size_t i = 0; i < values_.size(); ++i) {
    check_size(values_[i], values_[0].size(), "values[" + std::to_string(i) + "]");
    check_finite(values_[i], "values[" + std::to_string(i) + "]");
  }
}

ReferenceSchedule::ReferenceSchedule(const Vector& value)
    : ReferenceSchedule(std::vector<Index>{0}, std::vector<Vector>{value}) {}

std::size_t ReferenceSchedule::segment(Index k) const noexcept {
  const auto it = std::upper_bound(starts_.begin(), starts_.end(), k);
  if (it == starts_.begin()) return 0;
  return static_cast<std::size_t>(it - starts_.begin()) - 1;
}

RedesignedTrackingMpc::RedesignedTrackingMpc(const model::LinearModel& model,
                                             const Constraints& constraints,
                                             const ReferenceSchedule& schedule,
                                             const std::vector<Index>& horizons,
                                             const TrackingMpcSettings& settings)
    : schedule_(schedule) {
  const std::size_t ns = schedule.num_segments();
  if (horizons.size() != ns && horizons.size() != 1) {
    throw InvalidArgument("horizons", "expected one horizon per segment (" + std::to_string(ns) +
                                          ") or a single one, got " +
                                          std::to_string(horizons.size()));
  }
  check_size(schedule.values()[0], model.p(), "schedule.values[0]");
  controllers_.reserve(ns);
  for (std::size_t i = 0; i < ns; ++i) {
    TrackingMpcSettings s = settings;
    s.horizon = horizons.size() == 1 ? horizons[0] : horizons[i];
    controllers_.emplace_back(model, constraints, s);
  }
}

const TrackingMpcResult& RedesignedTrackingMpc::control(Index k, const VectorCRef& x) noexcept {
  const std::size_t i = schedule_.segment(k);
  return controllers_[i].control(x, schedule_.values()[i]);
}

namespace {
void allocate(ClosedLoopTrace& t, const model::LinearModel& plant, Index steps, Index nx) {
  t.x = Matrix::Zero(nx, steps + 1);
  t.u = Matrix::Zero(plant.m(), steps);
  t.r = Matrix::Zero(plant.p(), steps);
  t.y = Matrix::Zero(plant.p(), steps);
  t.r_a = Matrix::Zero(plant.p(), steps);
  t.x_s = Matrix::Zero(nx, steps);
  t.cost = Vector::Zero(steps);
  t.solve_time_us = Vector::Zero(steps);
  t.status.assign(static_cast<std::size_t>(steps), Status::NotSetUp);
  t.fallback.assign(static_cast<std::size_t>(steps), Fallback::None);
}

void check_run(const model::LinearModel& plant, const Vector& x0, Index steps) {
  check_size(x0, plant.n(), "x0");
  check_finite(x0, "x0");
  if (steps < 0) throw InvalidArgument("steps", "expected steps >= 0");
}

template <class Result>
void record(ClosedLoopTrace& t, const model::LinearModel& plant, Index k, const Vector& r,
            const Result& res) {
  const auto sk = static_cast<std::size_t>(k);
  t.u.col(k) = res.u;
  t.r.col(k) = r;
  t.y.col(k) = plant.C() * t.x.col(k);
  if (plant.D().size()) t.y.col(k) += plant.D() * res.u;
  t.cost(k) = res.cost;
  t.solve_time_us(k) = res.solve_time_us;
  t.status[sk] = res.status;
  t.fallback[sk] = res.fallback;
  if (res.status != Status::Optimal) ++t.failures;
  t.x.col(k + 1) = plant.A() * t.x.col(k) + plant.B() * res.u;
}
}  // namespace

// The receding-horizon loop (7) shared by both controllers; `steady` stores the step's
// steady state x_s and its output r_a from the controller's result.
template <class Controller, class Steady>
ClosedLoopTrace run_loop(Controller& controller, const model::LinearModel& plant, const Vector& x0,
                         const ReferenceSchedule& reference, Index steps, Steady steady) {
  check_run(plant, x0, steps);
  ClosedLoopTrace t;
  allocate(t, plant, steps, plant.n());
  t.x.col(0) = x0;
  Vector x(plant.n());
  for (Index k = 0; k < steps; ++k) {
    x = t.x.col(k);
    const Vector& r = reference.at(k);
    const auto& res = controller.control(x, r);
    steady(t, k, res);
    record(t, plant, k, r, res);
  }
  return t;
}

ClosedLoopTrace simulate(TrackingMpc& controller, const model::LinearModel& plant, const Vector& x0,
                         const ReferenceSchedule& reference, Index steps) {
  return run_loop(controller, plant, x0, reference, steps,
                  [&](ClosedLoopTrace& t, Index k, const TrackingMpcResult& res) {
                    t.x_s.col(k) = res.x_r;
                    t.r_a.col(k) = plant.C() * res.x_r;
                    if (plant.D().size()) t.r_a.col(k) += plant.D() * res.u_r;
                  });
}

ClosedLoopTrace simulate(MpcForTracking& controller, const model::LinearModel& plant,
                         const Vector& x0, const ReferenceSchedule& reference, Index steps) {
  return run_loop(controller, plant, x0, reference, steps,
                  [](ClosedLoopTrace& t, Index k, const MpcForTrackingResult& res) {
                    t.x_s.col(k) = res.x_s;
                    t.r_a.col(k) = res.r_a;
                  });
}

ClosedLoopTrace simulate(RedesignedTrackingMpc& controller, const model::LinearModel& plant,
                         const Vector& x0, Index steps) {
  check_run(plant, x0, steps);
  ClosedLoopTrace t;
  allocate(t, plant, steps, plant.n());
  t.x.col(0) = x0;
  Vector x(plant.n());
  for (Index k = 0; k < steps; ++k) {
    x = t.x.col(k);
    const TrackingMpcResult& res = controller.control(k, x);
    t.x_s.col(k) = res.x_r;
    t.r_a.col(k) = plant.C() * res.x_r;
    record(t, plant, k, controller.schedule().at(k), res);
  }
  return t;
}

}  // namespace trackmpc::mpc
