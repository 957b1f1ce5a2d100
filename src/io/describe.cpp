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
  if (M.size() == 0) {
    os << "default";
  } else if (is_scaled_identity(M, s)) {
    os << s << "*I" << M.rows();
  } else if (M.isDiagonal(0.0)) {
    os << "diag" << vec(M.diagonal());
  } else {
    os << M.rows() << "x" << M.cols() << " matrix";
  }
  return os.str();
}

std::string offset_cost(const Scenario& s, const mpc::MpcForTrackingSettings& c) {
  std::ostringstream os;
  os << file_name(c.offset);
  switch (c.offset) {
    case mpc::OffsetCost::StateQuadratic:
      if (c.T.size() > 0) {
        os << " (T = " << weight(c.T) << ")";
      } else {
        os << " (T = " << (s.T_scale ? *s.T_scale : 100.0) << "*P)";
      }
      break;
    case mpc::OffsetCost::OutputQuadratic:
      os << " (Qs = " << weight(c.Q_s) << ", Rs = " << weight(c.R_s) << ")";
      break;
    default: os << " (alpha = " << c.alpha << ")"; break;
  }
  return os.str();
}

// The preview line (none without preview): r(k..k+N) and its weight.
void describe_preview(std::ostringstream& os, Index preview, const Matrix& Q_preview) {
  if (preview == 0) return;
  os << "             preview r(k..k+" << preview << "), Q_preview = " << weight(Q_preview) << "\n";
}

// The controller's lines: kind, horizon, weights, terminal ingredient, target or offset cost.
void describe_controller(std::ostringstream& os, const Scenario& s) {
  os << "controller   " << to_string(s.controller_kind());
  const mpc::TargetSettings* target = nullptr;
  const qp::QpSettings* qp = nullptr;
  if (const auto* t = std::get_if<mpc::TargetLqrSettings>(&s.controller)) {
    os << ", LQR Q = " << weight(t->Q) << ", R = " << weight(t->R) << "\n";
    target = &t->target;
    qp = &t->target.qp;
  } else if (const auto* c = std::get_if<mpc::TrackingMpcSettings>(&s.controller)) {
    os << ", N = " << c->horizon << ", Q = " << weight(c->Q) << ", R = " << weight(c->R)
       << ", terminal " << file_name(c->terminal) << "\n";
    describe_preview(os, c->preview, c->Q_preview);
    target = &c->target;
    qp = &c->qp;
  } else if (const auto* p = std::get_if<mpc::PeriodicMpcSettings>(&s.controller)) {
    os << ", N = " << p->horizon << ", period T = " << p->period << ", Q = " << weight(p->Q)
       << ", R = " << weight(p->R) << ", S = " << weight(p->S) << ", lambda = " << p->lambda
       << ", terminal x(N) = x_r(N)\n";
    qp = &p->qp;
  } else if (const auto* h = std::get_if<mpc::HarmonicMpcSettings>(&s.controller)) {
    os << ", N = " << h->horizon << ", period T = " << h->period << ", Q = " << weight(h->Q)
       << ", R = " << weight(h->R) << ", S = " << weight(h->S) << ", lambda = " << h->lambda
       << ", facets " << (h->facets ? std::to_string(h->facets) : std::string("auto")) << "\n";
    qp = &h->qp;
  } else {
    const auto& m = std::get<mpc::MpcForTrackingSettings>(s.controller);
    os << ", N = " << m.horizon << ", Q = " << weight(m.Q) << ", R = " << weight(m.R)
       << ", terminal " << file_name(m.terminal) << "\n";
    describe_preview(os, m.preview, m.Q_preview);
    os << "             lambda = " << m.lambda << ", offset cost " << offset_cost(s, m) << "\n";
    qp = &m.qp;
  }
  if (target) {
    os << "             target (5): Qs = " << weight(target->Q_s)
       << ", Rs = " << weight(target->R_s) << "\n";
  }
  os << "solver       " << s.solver << ", max_iterations = ";
  if (qp->max_iterations > 0) {
    os << qp->max_iterations;
  } else {
    os << "auto";
  }
  os << ", tolerance = " << qp->tol_primal << "\n";
}

void describe_plant(std::ostream& os, const PlantSpec& p) {
  if (p.cstr) {
    os << "plant        the nonlinear CSTR (sim::CstrPlant), deviation variables around its "
          "steady state x_s = "
       << vec(p.cstr->steady.x) << ", u_s = " << vec(p.cstr->steady.u)
       << "; x0 - x_s = " << vec(p.x0);
    if (p.cstr->inlet_flow_step != 0.0) {
      os << ", inlet flow x" << 1.0 + p.cstr->inlet_flow_step << " from t = " << p.disturbance_start
         << " s";
    }
  } else {
    os << "plant        " << (p.model ? "its own model" : "the prediction model")
       << ", x0 = " << vec(p.x0);
    if (!p.input_disturbance.isZero(0.0) || !p.state_disturbance.isZero(0.0) ||
        !p.output_disturbance.isZero(0.0)) {
      os << ", constant disturbance from t = " << p.disturbance_start << " s";
    }
  }
  if (!p.process_noise.isZero(0.0) || !p.measurement_noise.isZero(0.0)) {
    os << ", noise (seed " << p.seed << ")";
  }
  os << "\n";
}

}  // namespace

std::string describe(const Scenario& s) {
  std::ostringstream os;
  const model::LinearModel& m = s.model;
  os << "scenario     " << s.name << (s.description.empty() ? "" : ": " + s.description) << "\n";
  os << "model        nx = " << m.n() << ", nu = " << m.m() << ", ny = " << m.p()
     << (s.continuous ? ", continuous-time, discretised (zero-order hold)" : ", discrete-time")
     << ", sample time " << m.sample_time() << " s" << (m.D().isZero(0.0) ? "" : ", with D")
     << (s.linearised_plant ? ", linearised from the plant at its steady state" : "") << "\n";
  os << "constraints  x: " << box(s.constraints.x_min, s.constraints.x_max) << "\n";
  os << "             u: " << box(s.constraints.u_min, s.constraints.u_max) << "\n";
  if (s.constraints.n_general() > 0) {
    os << "             " << s.constraints.n_general() << " general polytope row(s)\n";
  }
  describe_controller(os, s);
  const EstimatorConfig& e = s.estimator;
  if (e.enabled) {
    os << "estimator    offset-free Kalman filter, " << e.disturbance_kind
       << " disturbance model, nd = " << e.disturbance.nd() << "\n";
  } else {
    os << "estimator    none (state feedback)\n";
  }
  describe_plant(os, s.plant);
  os << "reference    " << s.reference_kind();
  if (s.reference.kind() == mpc::Reference::Kind::Piecewise) {
    os << ", " << s.reference.times().size() << " value(s)";
    if (!s.reference_file.empty()) os << " from " << s.reference_file;
  }
  os << "\n";
  os << "duration     " << s.duration << " s (" << s.steps() << " samples)\n";
  if (s.sets.in_file) {
    os << "sets         " << s.sets.references.size() << " reference(s), " << s.sets.horizons.size()
       << " horizon(s): written by run beside the trace\n";
  }
  if (!s.variants.empty()) {
    os << "variants     " << s.variants.size() << " runs:";
    for (const Scenario& v : s.variants) os << " " << v.variant;
    os << "\n";
  }
  return os.str();
}

}  // namespace trackmpc::io
