#pragma once
// Shared pieces of the seed's Fig. 1 / Fig. 2 demos (theory.md B): the double integrator, its
// constraints, the nominal closed loop (sim::ClosedLoop on an LtiPlant of the model) and JSON
// helpers for polygons and trajectories.
#include <nlohmann/json.hpp>
#include <utility>

#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/sets/polyhedron.hpp"
#include "trackmpc/sim/closed_loop.hpp"
#include "trackmpc/sim/plant.hpp"
#include "trackmpc/sim/trace.hpp"

namespace trackmpc::apps::mpc_demo {

inline model::LinearModel double_integrator() {
  Matrix A(2, 2), B(2, 2), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0, 0.5, 1, 0.5;
  C << 1, 0;
  return model::LinearModel(A, B, C);
}

inline mpc::Constraints seed_constraints() {
  return mpc::Constraints::symmetric_box(2, 5.0, 2, 0.3);
}

inline Vector vec2(double a, double b) {
  return (Vector(2) << a, b).finished();
}
inline Vector vec1(double a) {
  return (Vector(1) << a).finished();
}

/// [[x, y], ...] counter-clockwise.
inline nlohmann::json polygon_json(const sets::Polygon& p) {
  nlohmann::json v = nlohmann::json::array();
  for (Index k = 0; k < p.num_vertices(); ++k) {
    v.push_back({p.vertices()(0, k), p.vertices()(1, k)});
  }
  return v;
}

/// The nominal closed loop x(k+1) = A x(k) + B u(k) of `controller` from x0 for `steps` samples
/// of the model's sample time, tracking `reference`.
inline sim::Trace nominal_closed_loop(mpc::Controller& controller, const model::LinearModel& plant,
                                      const Vector& x0, mpc::Reference reference, Index steps) {
  sim::LtiPlant lti(plant, x0);
  sim::ClosedLoopSettings settings;
  settings.steps = steps;
  settings.sample_time = plant.sample_time();
  sim::ClosedLoop loop(lti, controller, std::move(reference), settings);
  loop.run();
  return loop.take_trace();
}

/// Column k of the state trajectory x(0), ..., x(steps): row k of trace.x, then trace.x_end.
inline Vector trajectory_state(const sim::Trace& trace, Index k) {
  return k < trace.size() ? Vector(trace.x.row(k).transpose()) : trace.x_end;
}

/// [[x1, x2, ...], ...]: x(0), ..., x(steps) (the trace's rows and its final state).
inline nlohmann::json trajectory_json(const sim::Trace& trace) {
  nlohmann::json v = nlohmann::json::array();
  for (Index k = 0; k <= trace.size(); ++k) {
    const Vector x = trajectory_state(trace, k);
    nlohmann::json c = nlohmann::json::array();
    for (Index i = 0; i < x.size(); ++i) c.push_back(x(i));
    v.push_back(c);
  }
  return v;
}

inline nlohmann::json vector_json(const Vector& x) {
  nlohmann::json v = nlohmann::json::array();
  for (Index i = 0; i < x.size(); ++i) v.push_back(x(i));
  return v;
}

}  // namespace trackmpc::apps::mpc_demo
