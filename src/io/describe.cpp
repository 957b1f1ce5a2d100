// `trackmpc check`: what a scenario would build, in a few lines.
#include <cmath>
#include <sstream>

#include "trackmpc/io/scenario.hpp"

namespace trackmpc::io {
namespace {

std::string vec(const Vector& v) {
  std::ostringstream os;
  os << "[";
  for (Index i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v(i);
  os << "]";
  return os.str();
}

std::string box(const Vector& lo, const Vector& hi) {
  if (!lo.allFinite() && !hi.allFinite() && (lo.array() == -INFINITY).all() &&
      (hi.array() == INFINITY).all()) {
    return "unbounded";
  }
  return vec(lo) + " <= . <= " + vec(hi);
}

bool is_scaled_identity(const Matrix& M, double& s) {
  s = M.size() > 0 ? M(0, 0) : 0.0;
  return M.rows() == M.cols() && (M - s * Matrix::Identity(M.rows(), M.cols())).isZero(0.0);
}

std::string weight(const Matrix& M) {
  double s = 0;
  std::ostringstream os;
  if (is_scaled_identity(M, s)) {
    os << s << "*I" << M.rows();
  } else if (M.isDiagonal(0.0)) {
    os << "diag" << vec(M.diagonal());
  } else {
    os << M.rows() << "x" << M.cols() << " matrix";
  }
  return os.str();
}

}  // namespace

std::string describe(const Scenario& s) {
  std::ostringstream os;
  const ModelSpec& m = s.model;
  os << "scenario     " << s.name << (s.description.empty() ? "" : ": " + s.description) << "\n";
  os << "model        nx = " << m.nx() << ", nu = " << m.nu() << ", ny = " << m.ny()
     << (m.continuous ? ", continuous-time, discretised (zero-order hold)" : ", discrete-time")
     << ", sample time " << m.sample_time << " s" << (m.D.isZero(0.0) ? "" : ", with D") << "\n";
  os << "constraints  x: " << box(s.constraints.x_min, s.constraints.x_max) << "\n";
  os << "             u: " << box(s.constraints.u_min, s.constraints.u_max) << "\n";
  if (!s.constraints.polytopes.empty()) {
    os << "             " << s.constraints.polytopes.size() << " general polytope(s)\n";
  }
  const ControllerSpec& c = s.controller;
  os << "controller   " << to_string(c.kind);
  if (c.kind != ControllerKind::Target) {
    os << ", N = " << c.N << ", Q = " << weight(c.Q) << ", R = " << weight(c.R) << ", terminal "
       << to_string(c.terminal);
  }
  os << "\n";
  if (c.kind == ControllerKind::MpcForTracking) {
    os << "             lambda = " << c.lambda << ", offset cost " << to_string(c.offset_cost.kind);
    switch (c.offset_cost.kind) {
      case OffsetCostSpec::Kind::StateQuadratic:
        if (c.offset_cost.T.size() > 0) {
          os << " (T = " << weight(c.offset_cost.T) << ")";
        } else {
          os << " (T = " << c.offset_cost.T_scale << "*P)";
        }
        break;
      case OffsetCostSpec::Kind::OutputQuadratic:
        os << " (Qs = " << weight(c.offset_cost.Qs) << ", Rs = " << weight(c.offset_cost.Rs) << ")";
        break;
      default: os << " (alpha = " << c.offset_cost.alpha << ")"; break;
    }
    os << "\n";
  } else {
    os << "             target (5): Qs = " << weight(c.target.Qs)
       << ", Rs = " << weight(c.target.Rs) << "\n";
  }
  if (c.kind != ControllerKind::Target) {
    os << "solver       " << c.solver.kind << ", max_iterations = " << c.solver.max_iterations
       << ", tolerance = " << c.solver.tolerance << "\n";
  }
  const EstimatorSpec& e = s.estimator;
  if (e.enabled) {
    os << "estimator    offset-free Kalman filter, " << e.disturbance
       << " disturbance model, nd = " << e.nd() << "\n";
  } else {
    os << "estimator    none (state feedback)\n";
  }
  const PlantSpec& p = s.plant;
  os << "plant        " << (p.own_model ? "its own model" : "the prediction model")
     << ", x0 = " << vec(p.x0);
  if (!p.input_disturbance.isZero(0.0) || !p.state_disturbance.isZero(0.0) ||
      !p.output_disturbance.isZero(0.0)) {
    os << ", constant disturbance from t = " << p.disturbance_start << " s";
  }
  if (!p.process_noise.isZero(0.0) || !p.measurement_noise.isZero(0.0)) {
    os << ", noise (seed " << p.seed << ")";
  }
  os << "\n";
  const ReferenceSpec& r = s.reference;
  os << "reference    " << to_string(r.kind);
  if (r.kind == ReferenceSpec::Kind::PiecewiseConstant || r.kind == ReferenceSpec::Kind::Csv) {
    os << ", " << r.times.size() << " value(s)";
    if (r.kind == ReferenceSpec::Kind::Csv) os << " from " << r.csv_file;
  }
  os << "\n";
  os << "duration     " << s.duration << " s (" << s.steps() << " samples)\n";
  return os.str();
}

}  // namespace trackmpc::io
