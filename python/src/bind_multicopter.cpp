// Python bindings of the multicopter layer: Vehicle, motion primitives, feasibility and
// collision tests, the replanner. (Flatness and piecewise polynomials are bound in their own
// file by their authors and called from bind_multicopter below.)
#include <cstdint>
#include <string>

#include "bind_multicopter_poly.hpp"
#include "bindings.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/multicopter.hpp"

namespace trackmpc::python {

namespace {

using namespace trackmpc::multicopter;

void bind_vehicle(py::module_& m) {
  py::class_<Vehicle>(m, "Vehicle", "Multicopter parameters (mass-normalised thrust, m/s²).")
      .def(py::init<>())
      .def_readwrite("mass", &Vehicle::mass, "kg")
      .def_readwrite("inertia", &Vehicle::inertia, "kg m², body frame")
      .def_readwrite("f_min", &Vehicle::f_min, "minimum mass-normalised thrust, m/s²")
      .def_readwrite("f_max", &Vehicle::f_max, "maximum mass-normalised thrust, m/s²")
      .def_readwrite("omega_max", &Vehicle::omega_max, "roll/pitch rate limit, rad/s")
      .def_readwrite("gravity", &Vehicle::gravity, "m/s², world frame")
      .def_readwrite("v_max", &Vehicle::v_max, "speed limit, m/s (0 = none)")
      .def("validate", &Vehicle::validate, "Raises InvalidArgument naming the bad field.");
}

// The primitive, or InvalidArgument when it was never generated (its evaluations would return
// NaN or zeros that look like a trajectory).
const MotionPrimitive& generated(const MotionPrimitive& p, const char* what) {
  if (!p.valid()) {
    throw InvalidArgument(std::string("MotionPrimitive.") + what,
                          "the primitive is not generated: call generate() first (or it failed)");
  }
  return p;
}

void bind_primitives(py::module_& m) {
  m.attr("FIX_NONE") = fix::none;
  m.attr("FIX_POSITION") = fix::position;
  m.attr("FIX_VELOCITY") = fix::velocity;
  m.attr("FIX_ACCELERATION") = fix::acceleration;
  m.attr("FIX_ALL") = fix::all;

  py::class_<EndState>(m, "EndState",
                       "A partial final state: `fixed` holds one mask per axis (FIX_* bits).")
      .def(py::init<>())
      .def_readwrite("position", &EndState::position)
      .def_readwrite("velocity", &EndState::velocity)
      .def_readwrite("acceleration", &EndState::acceleration)
      .def_readwrite("fixed", &EndState::fixed)
      .def_static("full", &EndState::full, py::arg("p"), py::arg("v"), py::arg("a"))
      .def_static("position_velocity", &EndState::position_velocity, py::arg("p"), py::arg("v"))
      .def_static("position_only", &EndState::position_only, py::arg("p"))
      .def_static("stop", &EndState::stop, py::arg("zero_acceleration") = true)
      .def_static("with_mask", &EndState::with_mask, py::arg("p"), py::arg("v"), py::arg("a"),
                  py::arg("mask"));

  py::class_<MotionPrimitive>(m, "MotionPrimitive",
                              "Minimum-jerk primitive of Mueller, Hehn & D'Andrea (T-RO 2015).")
      .def(py::init<>())
      .def("generate", &MotionPrimitive::generate, py::arg("p0"), py::arg("v0"), py::arg("a0"),
           py::arg("end"), py::arg("T"),
           "Computes the primitive; returns Status.Ok or Status.InvalidInput.")
      .def(
          "tail",
          [](const MotionPrimitive& p, double t0) {
            MotionPrimitive out;
            p.tail(t0, out);
            return out;
          },
          py::arg("t0"),
          "The rest from t0 on, re-timed to start at 0 (invalid unless 0 <= t0 < T).")
      .def_property_readonly("valid", &MotionPrimitive::valid)
      .def_property_readonly("duration", &MotionPrimitive::duration)
      .def_property_readonly("alpha", &MotionPrimitive::alpha)
      .def_property_readonly("beta", &MotionPrimitive::beta)
      .def_property_readonly("gamma", &MotionPrimitive::gamma)
      .def_property_readonly(
          "cost", [](const MotionPrimitive& p) { return generated(p, "cost").cost(); },
          "J = (1/T)∫‖jerk‖²dt")
      .def(
          "axis_cost",
          [](const MotionPrimitive& p, int k) { return generated(p, "axis_cost").axis_cost(k); },
          py::arg("k"))
      .def(
          "position",
          [](const MotionPrimitive& p, double t) { return generated(p, "position").position(t); },
          py::arg("t"))
      .def(
          "velocity",
          [](const MotionPrimitive& p, double t) { return generated(p, "velocity").velocity(t); },
          py::arg("t"))
      .def(
          "acceleration",
          [](const MotionPrimitive& p, double t) {
            return generated(p, "acceleration").acceleration(t);
          },
          py::arg("t"))
      .def(
          "jerk", [](const MotionPrimitive& p, double t) { return generated(p, "jerk").jerk(t); },
          py::arg("t"))
      .def(
          "sample",
          [](const MotionPrimitive& prim, const Eigen::VectorXd& t) {
            generated(prim, "sample");
            return sample_kinematics(
                t, [&](Eigen::Index, double ti, Vector3& p, Vector3& v, Vector3& a, Vector3& j) {
                  p = prim.position(ti);
                  v = prim.velocity(ti);
                  a = prim.acceleration(ti);
                  j = prim.jerk(ti);
                });
          },
          py::arg("t"), "Arrays (len(t) x 3) of position, velocity, acceleration and jerk.");
}

void bind_feasibility(py::module_& m) {
  py::enum_<InputFeasibility>(m, "InputFeasibility")
      .value("Feasible", InputFeasibility::Feasible)
      .value("InfeasibleThrustHigh", InputFeasibility::InfeasibleThrustHigh)
      .value("InfeasibleThrustLow", InputFeasibility::InfeasibleThrustLow)
      .value("InfeasibleRates", InputFeasibility::InfeasibleRates)
      .value("Indeterminable", InputFeasibility::Indeterminable)
      .def_property_readonly("text", [](InputFeasibility v) { return std::string(to_string(v)); });

  py::class_<FeasibilityChecker>(m, "FeasibilityChecker",
                                 "Thrust/body-rate (conservative, recursive) and speed tests.")
      .def(py::init<const Vehicle&, double>(), py::arg("vehicle"), py::arg("min_section") = 0.02)
      .def("check_input", &FeasibilityChecker::check_input, py::arg("primitive"))
      .def("check_velocity", &FeasibilityChecker::check_velocity, py::arg("primitive"))
      .def_property_readonly("vehicle", &FeasibilityChecker::vehicle)
      .def_property_readonly("min_section", &FeasibilityChecker::min_section);

  m.def(
      "thrust_and_rate",
      [](const MotionPrimitive& p, const Vector3& g, double t) {
        double f = 0, w = 0;
        thrust_and_rate(p, g, t, f, w);
        return py::make_tuple(f, w);
      },
      py::arg("primitive"), py::arg("gravity"), py::arg("t"),
      "(thrust, |ω_xy|) at time t: exact thrust and flatness body rate.");
  m.def("max_speed", &max_speed, py::arg("primitive"));
}

void bind_collision(py::module_& m) {
  py::class_<HalfSpace>(m, "HalfSpace", "Allowed side normalᵀ(s − point) > 0.")
      .def(py::init<>())
      .def(py::init([](const Vector3& p, const Vector3& n) {
             return HalfSpace{p, n};
           }),
           py::arg("point"), py::arg("normal"))
      .def_readwrite("point", &HalfSpace::point)
      .def_readwrite("normal", &HalfSpace::normal)
      .def("validate", [](const HalfSpace& h) { h.validate(); });
  py::class_<Box>(m, "Box", "Closed axis-aligned box [lower, upper].")
      .def(py::init<>())
      .def(py::init([](const Vector3& lo, const Vector3& hi) {
             return Box{lo, hi};
           }),
           py::arg("lower"), py::arg("upper"))
      .def_readwrite("lower", &Box::lower)
      .def_readwrite("upper", &Box::upper)
      .def("contains", &Box::contains, py::arg("p"))
      .def("validate", [](const Box& b) { b.validate(); });
  py::class_<Environment>(m, "Environment")
      .def(py::init<>())
      .def_readwrite("half_spaces", &Environment::half_spaces)
      .def_readwrite("obstacles", &Environment::obstacles)
      .def_readwrite("has_arena", &Environment::has_arena)
      .def_readwrite("arena", &Environment::arena)
      .def("validate", &Environment::validate);
  py::enum_<CollisionVerdict>(m, "CollisionVerdict")
      .value("Free", CollisionVerdict::Free)
      .value("HalfSpace", CollisionVerdict::HalfSpace)
      .value("Arena", CollisionVerdict::Arena)
      .value("Obstacle", CollisionVerdict::Obstacle)
      .value("InvalidPrimitive", CollisionVerdict::InvalidPrimitive);
  m.def("floor_plane", &floor_plane, py::arg("height") = 0.0);
  m.def("stays_in_half_space", &stays_in_half_space, py::arg("primitive"), py::arg("half_space"));
  m.def("min_half_space_distance", &min_half_space_distance, py::arg("primitive"),
        py::arg("half_space"));
  m.def("avoids_box", &avoids_box, py::arg("primitive"), py::arg("box"));
  m.def("stays_inside_box", &stays_inside_box, py::arg("primitive"), py::arg("box"));
  m.def("check_collision", &check_collision, py::arg("primitive"), py::arg("environment"));
}

void bind_goal(py::module_& m) {
  py::class_<Goal> goal(m, "Goal");
  py::enum_<Goal::Kind>(goal, "Kind")
      .value("Point", Goal::Kind::Point)
      .value("Region", Goal::Kind::Region)
      .value("Stop", Goal::Kind::Stop);
  goal.def(py::init<>())
      .def_readwrite("kind", &Goal::kind)
      .def_readwrite("position", &Goal::position)
      .def_readwrite("velocity", &Goal::velocity)
      .def_readwrite("acceleration", &Goal::acceleration)
      .def_readwrite("fix_velocity", &Goal::fix_velocity)
      .def_readwrite("fix_acceleration", &Goal::fix_acceleration)
      .def_readwrite("region", &Goal::region)
      .def_readwrite("moving", &Goal::moving)
      .def_static("point", py::overload_cast<const Vector3&, const Vector3&>(&Goal::point),
                  py::arg("p"), py::arg("v") = Vector3::Zero())
      .def_static("point_full",
                  py::overload_cast<const Vector3&, const Vector3&, const Vector3&>(&Goal::point),
                  py::arg("p"), py::arg("v"), py::arg("a"))
      .def_static("moving_point", &Goal::moving_point, py::arg("p"), py::arg("v"))
      .def_static("point_only", &Goal::point_only, py::arg("p"))
      .def_static("region_at_rest", &Goal::region_at_rest, py::arg("box"))
      .def_static("stop", &Goal::stop, py::arg("zero_acceleration") = true);
}

void bind_replan_fallbacks(py::module_& m) {
  py::enum_<ReplanFallback>(m, "ReplanFallback",
                            "What Replanner.plan flies when no candidate is feasible.")
      .value("KeepLastFeasible", ReplanFallback::KeepLastFeasible)
      .value("EmergencyStop", ReplanFallback::EmergencyStop)
      .def_property_readonly("text", [](ReplanFallback f) { return std::string(to_string(f)); });
  py::enum_<ReplanFallbackUsed>(m, "ReplanFallbackUsed",
                                "What ReplannerResult.primitive is (NoFallback: a fresh plan).")
      .value("NoFallback", ReplanFallbackUsed::None)
      .value("LastFeasible", ReplanFallbackUsed::LastFeasible)
      .value("EmergencyStop", ReplanFallbackUsed::EmergencyStop)
      .def_property_readonly("text",
                             [](ReplanFallbackUsed f) { return std::string(to_string(f)); });
}

void bind_replanner_settings_and_result(py::module_& m) {
  py::class_<ReplannerSettings>(m, "ReplannerSettings")
      .def(py::init<>())
      .def_readwrite("fallback", &ReplannerSettings::fallback)
      .def_readwrite("min_duration", &ReplannerSettings::min_duration)
      .def_readwrite("max_duration", &ReplannerSettings::max_duration)
      .def_readwrite("num_durations", &ReplannerSettings::num_durations)
      .def_readwrite("region_samples", &ReplannerSettings::region_samples)
      .def_readwrite("duration_weight", &ReplannerSettings::duration_weight)
      .def_readwrite("min_section", &ReplannerSettings::min_section)
      .def_readwrite("test_all", &ReplannerSettings::test_all);

  py::class_<ReplannerResult>(m, "ReplannerResult")
      .def(py::init<>())
      .def_readonly("status", &ReplannerResult::status)
      .def_readonly("fallback", &ReplannerResult::fallback)
      .def_readonly("flyable", &ReplannerResult::flyable)
      .def_readonly("plan_age", &ReplannerResult::plan_age, "s since primitive was planned")
      .def_readonly("primitive", &ReplannerResult::primitive)
      .def_readonly("cost", &ReplannerResult::cost)
      .def_readonly("candidates_generated", &ReplannerResult::candidates_generated)
      .def_readonly("candidates_tested", &ReplannerResult::candidates_tested)
      .def_readonly("candidates_feasible", &ReplannerResult::candidates_feasible)
      .def_readonly("rejected_thrust_high", &ReplannerResult::rejected_thrust_high)
      .def_readonly("rejected_thrust_low", &ReplannerResult::rejected_thrust_low)
      .def_readonly("rejected_rates", &ReplannerResult::rejected_rates)
      .def_readonly("rejected_indeterminable", &ReplannerResult::rejected_indeterminable)
      .def_readonly("rejected_velocity", &ReplannerResult::rejected_velocity)
      .def_readonly("rejected_position", &ReplannerResult::rejected_position)
      .def_readonly("solve_time_us", &ReplannerResult::solve_time_us);
}

// Needs Vehicle, Environment, Goal, ReplannerSettings and ReplannerResult bound first.
void bind_replanner_class(py::module_& m) {
  py::class_<Replanner>(m, "Replanner",
                        "Cheapest feasible primitive over a grid of durations × end states.")
      .def(py::init<const Vehicle&, const Environment&, const ReplannerSettings&>(),
           py::arg("vehicle"), py::arg("environment") = Environment{},
           py::arg("settings") = ReplannerSettings{})
      .def(
          "plan",
          [](Replanner& r, const Vector3& p0, const Vector3& v0, const Vector3& a0, const Goal& g,
             double t) {
            ReplannerResult out;
            r.plan(p0, v0, a0, g, t, out);
            return out;
          },
          py::arg("p0"), py::arg("v0"), py::arg("a0"), py::arg("goal"), py::arg("t") = 0.0,
          "Plans at time t (s; the fallback continues the last feasible primitive from t minus "
          "the time it was planned at).")
      .def("reset", &Replanner::reset, "Forget the remembered primitive.")
      .def_property_readonly("has_kept", &Replanner::has_kept)
      .def_property_readonly("kept", &Replanner::kept)
      .def_property_readonly("kept_since", &Replanner::kept_since)
      .def_property_readonly("max_candidates", &Replanner::max_candidates)
      .def_property_readonly("durations", &Replanner::durations)
      .def("set_environment", &Replanner::set_environment, py::arg("environment"));
}

// Needs Replanner bound first.
void bind_replanning_loop(py::module_& m) {
  py::class_<ReplanningLoopSettings>(m, "ReplanningLoopSettings")
      .def(py::init<>())
      .def_readwrite("period", &ReplanningLoopSettings::period, "s between plan() calls")
      .def_readwrite("duration", &ReplanningLoopSettings::duration, "s, whole periods")
      .def_readwrite("sample_time", &ReplanningLoopSettings::sample_time,
                     "s between samples (0: one a period)");
  py::class_<ReplanningLoop>(m, "ReplanningLoop",
                             "Plan every period, fly the result for one period, record samples.")
      .def(py::init<Replanner&, const Vector3&, const Vector3&, const Vector3&,
                    const ReplanningLoopSettings&>(),
           py::arg("planner"), py::arg("p0"), py::arg("v0"), py::arg("a0"),
           py::arg("settings") = ReplanningLoopSettings{}, py::keep_alive<1, 2>())
      .def("step", &ReplanningLoop::step, py::arg("goal"),
           "Status.Working after flying a period, Status.Ok once the run is over.")
      .def_property_readonly("time", &ReplanningLoop::time)
      .def_property_readonly("position", &ReplanningLoop::position)
      .def_property_readonly("velocity", &ReplanningLoop::velocity)
      .def_property_readonly("acceleration", &ReplanningLoop::acceleration)
      .def_property_readonly(
          "result", [](const ReplanningLoop& l) { return ReplannerResult(l.result()); },
          "the planner's result of the last step (a copy)")
      .def_property_readonly("calls", &ReplanningLoop::calls)
      .def_property_readonly("steps_done", &ReplanningLoop::steps_done)
      .def_property_readonly("samples_per_period", &ReplanningLoop::samples_per_period)
      .def_property_readonly(
          "samples", [](const ReplanningLoop& l) { return Matrix(l.samples()); },
          "rows t, p, v, a, j, thrust, rate (a copy)")
      .def_property_readonly("fresh_plans", &ReplanningLoop::fresh_plans)
      .def_property_readonly("kept_last_feasible", &ReplanningLoop::kept_last_feasible)
      .def_property_readonly("emergency_stops", &ReplanningLoop::emergency_stops)
      .def_property_readonly("not_flyable", &ReplanningLoop::not_flyable);
}

void bind_replanner(py::module_& m) {
  bind_goal(m);
  bind_replan_fallbacks(m);
  bind_replanner_settings_and_result(m);
  bind_replanner_class(m);
  bind_replanning_loop(m);
}

}  // namespace

void bind_multicopter(py::module_& m) {
  bind_vehicle(m);
  bind_primitives(m);
  bind_feasibility(m);
  bind_collision(m);
  bind_replanner(m);
  bind_multicopter_poly(m);  // flatness, polynomials, waypoints (needs Vehicle bound above)
  bind_jerk_limited(m);
}

}  // namespace trackmpc::python
