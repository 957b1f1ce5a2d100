#pragma once
// Shared pieces of the seed's Fig. 1 / Fig. 2 demos (theory.md B): the double integrator, its
// constraints and JSON helpers for polygons and trajectories.
#include <nlohmann/json.hpp>

#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/sets/polyhedron.hpp"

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

inline nlohmann::json columns_json(const Matrix& M) {
  nlohmann::json v = nlohmann::json::array();
  for (Index k = 0; k < M.cols(); ++k) {
    nlohmann::json c = nlohmann::json::array();
    for (Index i = 0; i < M.rows(); ++i) c.push_back(M(i, k));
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
