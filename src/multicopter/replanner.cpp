#include "trackmpc/multicopter/replanner.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "trackmpc/core/error.hpp"
#include "trackmpc/core/timer.hpp"

namespace trackmpc::multicopter {

Goal Goal::point(const Vector3& p, const Vector3& v) {
  Goal g;
  g.kind = Kind::Point;
  g.position = p;
  g.velocity = v;
  return g;
}

Goal Goal::point(const Vector3& p, const Vector3& v, const Vector3& a) {
  Goal g = point(p, v);
  g.acceleration = a;
  return g;
}

Goal Goal::moving_point(const Vector3& p, const Vector3& v) {
  Goal g = point(p, v);
  g.fix_acceleration = false;
  g.moving = true;
  return g;
}

Goal Goal::point_only(const Vector3& p) {
  Goal g = point(p);
  g.fix_velocity = false;
  g.fix_acceleration = false;
  return g;
}

Goal Goal::region_at_rest(const Box& box) {
  Goal g;
  g.kind = Kind::Region;
  g.region = box;
  return g;
}

Goal Goal::stop(bool zero_acceleration) {
  Goal g;
  g.kind = Kind::Stop;
  g.fix_acceleration = zero_acceleration;
  return g;
}

const char* to_string(ReplanFallback fallback) noexcept {
  switch (fallback) {
    case ReplanFallback::KeepLastFeasible: return "keep last feasible";
    case ReplanFallback::EmergencyStop: return "emergency stop";
  }
  return "unknown";
}

const char* to_string(ReplanFallbackUsed fallback) noexcept {
  switch (fallback) {
    case ReplanFallbackUsed::None: return "none";
    case ReplanFallbackUsed::LastFeasible: return "last feasible";
    case ReplanFallbackUsed::EmergencyStop: return "emergency stop";
  }
  return "unknown";
}

namespace {
// A kept primitive with less than this left (s) counts as exhausted: its tail would be flown
// for a negligible time and then held.
constexpr double kExhaustedTolerance = 1e-9;

void check_setting(bool ok, const char* name, const std::string& what) {
  if (!ok) throw InvalidArgument(std::string("ReplannerSettings.") + name, what);
}
}  // namespace

Replanner::Replanner(const Vehicle& vehicle, const Environment& environment,
                     const ReplannerSettings& settings)
    : checker_(vehicle, settings.min_section), settings_(settings) {
  const auto& s = settings;
  check_setting(std::isfinite(s.min_duration) && s.min_duration > 0.0, "min_duration",
                "expected a finite duration > 0 s, got " + std::to_string(s.min_duration));
  check_setting(std::isfinite(s.max_duration) && s.max_duration >= s.min_duration, "max_duration",
                "expected a finite duration >= min_duration = " + std::to_string(s.min_duration) +
                    " s, got " + std::to_string(s.max_duration));
  check_setting(s.num_durations >= 1 && s.num_durations <= 10000, "num_durations",
                "expected 1..10000, got " + std::to_string(s.num_durations));
  check_setting(s.region_samples >= 1 && s.region_samples <= 50, "region_samples",
                "expected 1..50, got " + std::to_string(s.region_samples));
  check_setting(std::isfinite(s.duration_weight) && s.duration_weight >= 0.0, "duration_weight",
                "expected a finite value >= 0, got " + std::to_string(s.duration_weight));
  check_setting(
      s.fallback == ReplanFallback::KeepLastFeasible || s.fallback == ReplanFallback::EmergencyStop,
      "fallback",
      "expected KeepLastFeasible or EmergencyStop, got " +
          std::to_string(static_cast<int>(s.fallback)));
  set_environment(environment);
  durations_.resize(s.num_durations);
  for (int i = 0; i < s.num_durations; ++i) {
    durations_[i] = s.num_durations == 1 ? s.min_duration
                                         : s.min_duration + (s.max_duration - s.min_duration) * i /
                                                                (s.num_durations - 1);
  }
  const int n_region = s.region_samples * s.region_samples * s.region_samples;
  const std::size_t n = static_cast<std::size_t>(s.num_durations) * n_region;
  candidates_.resize(n);
  costs_.resize(n);
  order_.resize(n);
}

void Replanner::set_environment(const Environment& environment) {
  environment.validate();
  environment_ = environment;
}

Status Replanner::plan(const Vector3& p0, const Vector3& v0, const Vector3& a0, const Goal& goal,
                       double t_now, ReplannerResult& result) noexcept {
  Stopwatch watch;
  result.fallback = ReplanFallbackUsed::None;
  result.flyable = false;
  result.primitive = MotionPrimitive();
  result.plan_age = 0.0;
  result.cost = 0.0;
  result.candidates_generated = result.candidates_tested = result.candidates_feasible = 0;
  result.rejected_thrust_high = result.rejected_thrust_low = result.rejected_rates = 0;
  result.rejected_indeterminable = result.rejected_velocity = result.rejected_position = 0;

  const bool state_ok = p0.allFinite() && v0.allFinite() && a0.allFinite();
  Status status = Status::InvalidInput;
  if (state_ok && std::isfinite(t_now)) {
    int cheapest = -1;
    const int best = search(p0, v0, a0, goal, result, true, cheapest);
    if (best >= 0) {
      result.primitive = candidates_[best];
      result.cost = costs_[best];
      result.flyable = true;
      keep(result.primitive, t_now, goal.kind == Goal::Kind::Stop, false);
      result.status = Status::Ok;
      result.solve_time_us = watch.elapsed_us();
      return Status::Ok;
    }
    if (cheapest >= 0) status = Status::PrimalInfeasible;  // else the goal was malformed
  }
  fall_back(p0, v0, a0, state_ok, t_now, result);
  result.status = status;
  result.solve_time_us = watch.elapsed_us();
  return status;
}

int Replanner::search(const Vector3& p0, const Vector3& v0, const Vector3& a0, const Goal& goal,
                      ReplannerResult& result, bool count, int& cheapest) noexcept {
  cheapest = -1;
  // End states: one for Point and Stop, a grid inside the box for Region.
  const std::uint8_t va_mask = std::uint8_t((goal.fix_velocity ? fix::velocity : 0) |
                                            (goal.fix_acceleration ? fix::acceleration : 0));
  EndState end;
  int n_end = 1;
  int m = 1;  // region samples per axis
  switch (goal.kind) {
    case Goal::Kind::Point:
      end = EndState::with_mask(goal.position, goal.velocity, goal.acceleration,
                                std::uint8_t(fix::position | va_mask));
      break;
    case Goal::Kind::Region: {
      const Box& b = goal.region;
      if (!b.lower.allFinite() || !b.upper.allFinite() ||
          !(b.lower.array() <= b.upper.array()).all()) {
        return -1;
      }
      end = EndState::with_mask(b.lower, goal.velocity, goal.acceleration,
                                std::uint8_t(fix::position | va_mask));
      m = settings_.region_samples;
      n_end = m * m * m;
      break;
    }
    case Goal::Kind::Stop: end = EndState::stop(goal.fix_acceleration); break;
    default: return -1;
  }

  // Generate every candidate and its ranking cost.
  int n = 0;
  for (const double T : durations_) {
    for (int e = 0; e < n_end; ++e) {
      if (goal.kind == Goal::Kind::Point && goal.moving) {
        end.position = goal.position + goal.velocity * T;
      } else if (goal.kind == Goal::Kind::Region) {
        // Cell centres of an m×m×m grid (the box's centre for m = 1).
        const int idx[3] = {e % m, (e / m) % m, e / (m * m)};
        for (int k = 0; k < 3; ++k) {
          end.position[k] = goal.region.lower[k] +
                            (goal.region.upper[k] - goal.region.lower[k]) * (idx[k] + 0.5) / m;
        }
      }
      MotionPrimitive& c = candidates_[n];
      if (c.generate(p0, v0, a0, end, T) != Status::Ok) return -1;
      costs_[n] = c.cost() + settings_.duration_weight * T;
      order_[n] = n;
      ++n;
    }
  }
  if (count) result.candidates_generated = n;
  std::sort(order_.begin(), order_.begin() + n,
            [this](int a, int b) { return costs_[a] < costs_[b]; });
  cheapest = order_[0];

  // Test in increasing cost: the first feasible one is the cheapest feasible.
  int best = -1;
  for (int i = 0; i < n; ++i) {
    const int id = order_[i];
    const MotionPrimitive& c = candidates_[id];
    const InputFeasibility in = checker_.check_input(c);
    bool ok = in == InputFeasibility::Feasible;
    if (ok && !checker_.check_velocity(c)) {
      ok = false;
      if (count) ++result.rejected_velocity;
    }
    if (ok && check_collision(c, environment_) != CollisionVerdict::Free) {
      ok = false;
      if (count) ++result.rejected_position;
    }
    if (count) {
      ++result.candidates_tested;
      switch (in) {
        case InputFeasibility::Feasible: break;
        case InputFeasibility::InfeasibleThrustHigh: ++result.rejected_thrust_high; break;
        case InputFeasibility::InfeasibleThrustLow: ++result.rejected_thrust_low; break;
        case InputFeasibility::InfeasibleRates: ++result.rejected_rates; break;
        case InputFeasibility::Indeterminable: ++result.rejected_indeterminable; break;
      }
      if (ok) ++result.candidates_feasible;
    }
    if (ok) {
      if (best < 0) best = id;
      if (!count || !settings_.test_all) break;
    }
  }
  return best;
}

void Replanner::fall_back(const Vector3& p0, const Vector3& v0, const Vector3& a0, bool state_ok,
                          double t_now, ReplannerResult& result) noexcept {
  const bool time_ok = std::isfinite(t_now);
  // Continue the remembered primitive from where a vehicle flying it is now. A tail of a
  // feasible primitive is feasible (a sub-interval of the one tested).
  if (kept_valid_ && time_ok &&
      (settings_.fallback == ReplanFallback::KeepLastFeasible || kept_is_stop_)) {
    const double tau = t_now - kept_since_;
    if (tau >= 0.0 && tau < kept_.duration() - kExhaustedTolerance &&
        kept_.tail(tau, result.primitive) == Status::Ok) {
      result.fallback =
          kept_by_fallback_ ? ReplanFallbackUsed::EmergencyStop : ReplanFallbackUsed::LastFeasible;
      result.flyable = true;
      result.plan_age = tau;
      result.cost =
          result.primitive.cost() + settings_.duration_weight * result.primitive.duration();
      return;
    }
  }
  // An emergency stop from the current state (F.0: only the final velocity fixed to zero, here
  // the acceleration too, so that the vehicle is left hovering).
  result.fallback = ReplanFallbackUsed::EmergencyStop;
  result.plan_age = 0.0;
  kept_valid_ = false;
  if (!state_ok) return;  // nothing can be planned from a NaN state: primitive stays invalid
  int cheapest = -1;
  const int best = search(p0, v0, a0, Goal::stop(true), result, false, cheapest);
  const int id = best >= 0 ? best : cheapest;
  if (id < 0) return;
  result.primitive = candidates_[id];
  result.cost = costs_[id];
  result.flyable = best >= 0;
  if (result.flyable && time_ok) keep(result.primitive, t_now, true, true);
}

void Replanner::keep(const MotionPrimitive& primitive, double t_now, bool is_stop,
                     bool by_fallback) noexcept {
  kept_ = primitive;
  kept_since_ = t_now;
  kept_valid_ = true;
  kept_is_stop_ = is_stop;
  kept_by_fallback_ = by_fallback;
}

}  // namespace trackmpc::multicopter
