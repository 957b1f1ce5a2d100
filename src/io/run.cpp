// Scenario -> controller + plant -> closed loop -> results; and the controller's sets.
#include "trackmpc/io/run.hpp"

#include <cmath>
#include <memory>
#include <random>
#include <sstream>

#include "io/json_util.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/estimation/offset_free_estimator.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/model/riccati.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/mpc_for_tracking.hpp"
#include "trackmpc/mpc/target.hpp"
#include "trackmpc/mpc/target_lqr.hpp"
#include "trackmpc/mpc/tracking_mpc.hpp"
#include "trackmpc/sets/polyhedron.hpp"
#include "trackmpc/sim/plant.hpp"

namespace trackmpc::io {
namespace {

using nlohmann::json;

model::LinearModel to_model(const ModelSpec& m) {
  return model::LinearModel(m.A, m.B, m.C, m.D, m.sample_time);
}

mpc::Constraints to_constraints(const ConstraintSpec& c) {
  mpc::Constraints z;
  z.x_min = c.x_min;
  z.x_max = c.x_max;
  z.u_min = c.u_min;
  z.u_max = c.u_max;
  const Index nx = c.x_min.size(), nu = c.u_min.size();
  Index q = 0;
  for (const auto& p : c.polytopes) q += p.h.size();
  z.H_x = Matrix::Zero(q, nx);
  z.H_u = Matrix::Zero(q, nu);
  z.h = Vector::Zero(q);
  Index k = 0;
  for (const auto& p : c.polytopes) {
    const Index r = p.h.size();
    switch (p.over) {
      case PolytopeSpec::Over::State: z.H_x.middleRows(k, r) = p.H; break;
      case PolytopeSpec::Over::Input: z.H_u.middleRows(k, r) = p.H; break;
      case PolytopeSpec::Over::StateInput:
        z.H_x.middleRows(k, r) = p.H.leftCols(nx);
        z.H_u.middleRows(k, r) = p.H.rightCols(nu);
        break;
    }
    z.h.segment(k, r) = p.h;
    k += r;
  }
  return z;
}

qp::QpSettings to_qp(const SolverSpec& s) {
  qp::QpSettings q;
  q.max_iterations = s.max_iterations;
  q.tol_primal = s.tolerance;
  q.tol_dual = s.tolerance;
  q.tol_complementarity = s.tolerance;
  return q;
}

// The scenario's disturbance model (empty when the estimator is off); the estimator ignores
// d_max, the MPC controllers need it for their terminal set.
estimation::DisturbanceModel to_disturbance(const EstimatorSpec& e) {
  estimation::DisturbanceModel d;
  if (e.enabled) {
    d.Bd = e.Bd;
    d.Dd = e.Cd;
    d.d_max = e.d_max;
  }
  return d;
}

mpc::TrackingMpcSettings tracking_settings(const Scenario& s, int horizon) {
  const ControllerSpec& c = s.controller;
  mpc::TrackingMpcSettings t;
  t.horizon = horizon;
  t.Q = c.Q;
  t.R = c.R;
  t.terminal = c.terminal == TerminalKind::Equality ? mpc::TerminalKind::Equality
                                                    : mpc::TerminalKind::InvariantSet;
  t.lambda = c.lambda;
  t.target.Q_s = c.target.Qs;
  t.target.R_s = c.target.Rs;
  t.target.qp = to_qp(c.solver);
  t.qp = to_qp(c.solver);
  return t;
}

mpc::MpcForTrackingSettings for_tracking_settings(const Scenario& s) {
  const ControllerSpec& c = s.controller;
  mpc::MpcForTrackingSettings t;
  t.horizon = c.N;
  t.Q = c.Q;
  t.R = c.R;
  t.terminal = c.terminal == TerminalKind::Equality ? mpc::TerminalKind::Equality
                                                    : mpc::TerminalKind::InvariantSet;
  t.lambda = c.lambda;
  switch (c.offset_cost.kind) {
    case OffsetCostSpec::Kind::StateQuadratic: t.offset = mpc::OffsetCost::StateQuadratic; break;
    case OffsetCostSpec::Kind::OutputQuadratic: t.offset = mpc::OffsetCost::OutputQuadratic; break;
    case OffsetCostSpec::Kind::OneNorm: t.offset = mpc::OffsetCost::StateOneNorm; break;
    case OffsetCostSpec::Kind::InfNorm: t.offset = mpc::OffsetCost::StateInfNorm; break;
  }
  if (c.offset_cost.T.size() > 0) {
    t.T = c.offset_cost.T;
  } else {
    // T = T_scale·P with P the LQR Riccati solution, the controller's own terminal cost.
    t.T = c.offset_cost.T_scale * model::lqr(s.model.A, s.model.B, c.Q, c.R).P;
  }
  t.Q_s = c.offset_cost.Qs;
  t.R_s = c.offset_cost.Rs;
  t.alpha = c.offset_cost.alpha;
  t.target.Q_s = c.target.Qs;
  t.target.R_s = c.target.Rs;
  t.target.qp = to_qp(c.solver);
  t.qp = to_qp(c.solver);
  return t;
}

// Adds the scenario file and the controller's location to a set-up failure.
[[noreturn]] void rethrow_located(const Scenario& s, const char* key) {
  const SourceLocation loc = s.locate(key);
  const std::string where = s.file + ":" + std::to_string(loc.line) + ":" +
                            std::to_string(loc.column) + ": " + key + ": setting up failed: ";
  try {
    throw;
  } catch (const ParseError&) {
    throw;
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(where + e.argument(),
                          std::string(e.what()).substr(e.argument().size() + 2));
  } catch (const NumericalError& e) {
    throw NumericalError(where + e.what());
  } catch (const InfeasibleError& e) {
    throw InfeasibleError(where + e.what());
  } catch (const Error& e) {
    throw Error(where + e.what());
  }
}

// The scenario's controller (through the mpc::Controller interface) and its set-up facts.
struct Controller {
  std::unique_ptr<mpc::Controller> controller;
  json facts;
};

template <class C>
void add_invariant_set_facts(const Scenario& s, const C& ctl, json& facts) {
  if (s.controller.terminal == TerminalKind::InvariantSet) {
    facts["invariant_set_rows"] = ctl.invariant_set().gamma.num_constraints();
    facts["invariant_set_iterations"] = ctl.invariant_set().iterations;
  }
}

Controller make_controller(const Scenario& s) {
  const model::LinearModel lm = to_model(s.model);
  const mpc::Constraints z = to_constraints(s.constraints);
  const estimation::DisturbanceModel dm = to_disturbance(s.estimator);
  Controller out;
  out.facts["kind"] = to_string(s.controller.kind);
  switch (s.controller.kind) {
    case ControllerKind::Target: {
      mpc::TargetLqrSettings ts;
      ts.Q = s.controller.Q;
      ts.R = s.controller.R;
      ts.lambda = s.controller.lambda;
      ts.target.Q_s = s.controller.target.Qs;
      ts.target.R_s = s.controller.target.Rs;
      ts.target.qp = to_qp(s.controller.solver);
      auto ctl = std::make_unique<mpc::TargetLqr>(lm, z, ts, dm);
      out.facts["K"] = detail::mat_json(ctl->K());
      out.facts["P"] = detail::mat_json(ctl->P());
      out.facts["n_theta"] = ctl->target().parametrisation().n_theta();
      out.controller = std::move(ctl);
      break;
    }
    case ControllerKind::TrackingMpc: {
      auto ctl =
          std::make_unique<mpc::TrackingMpc>(lm, z, tracking_settings(s, s.controller.N), dm);
      out.facts["K"] = detail::mat_json(ctl->K());
      out.facts["P"] = detail::mat_json(ctl->P());
      out.facts["n_theta"] = ctl->target().parametrisation().n_theta();
      add_invariant_set_facts(s, *ctl, out.facts);
      out.controller = std::move(ctl);
      break;
    }
    case ControllerKind::MpcForTracking: {
      auto ctl = std::make_unique<mpc::MpcForTracking>(lm, z, for_tracking_settings(s), dm);
      out.facts["K"] = detail::mat_json(ctl->K());
      out.facts["P"] = detail::mat_json(ctl->P());
      out.facts["n_theta"] = ctl->parametrisation().n_theta();
      out.facts["qp_variables"] = ctl->qp_variables();
      out.facts["qp_constraints"] = ctl->qp_constraints();
      add_invariant_set_facts(s, *ctl, out.facts);
      out.controller = std::move(ctl);
      break;
    }
  }
  return out;
}

// The offset-free estimator of theory.md D: a steady-state Kalman filter (filter form) on the
// augmented model (10), started at the file's x0, d0.
std::unique_ptr<estimation::OffsetFreeEstimator> make_estimator(const Scenario& s) {
  const EstimatorSpec& e = s.estimator;
  estimation::KalmanSettings ks;
  ks.Qx = e.Qx;
  ks.Qd = e.Qd;
  ks.Rv = e.Rv;
  auto est =
      std::make_unique<estimation::OffsetFreeEstimator>(to_model(s.model), to_disturbance(e), ks);
  est->reset(e.x0, e.d0);
  return est;
}

mpc::Reference to_reference(const ReferenceSpec& r) {
  switch (r.kind) {
    case ReferenceSpec::Kind::PiecewiseConstant:
    case ReferenceSpec::Kind::Csv: return mpc::Reference::piecewise(r.times, r.values);
    case ReferenceSpec::Kind::Ramp: return mpc::Reference::ramp(r.initial, r.slope, r.start);
    case ReferenceSpec::Kind::Sine:
      return mpc::Reference::sine(r.offset, r.amplitude, r.period, r.phase);
  }
  throw InvalidArgument("reference.kind", "unknown kind");
}

// The scenario's plant: x⁺ = A x + B (u + d_u) + d_x + w, y = C x + D u⁻ + d_y + v, the
// constant disturbances acting from the first sample at or after disturbance_start.
std::unique_ptr<sim::LtiPlant> make_plant(const PlantSpec& p, double sample_time) {
  const model::LinearModel lm = to_model(p.model);
  auto plant = std::make_unique<sim::LtiPlant>(lm, p.x0);
  const Index n = lm.n(), m = lm.m(), q = lm.p();
  const auto start =
      static_cast<Index>(std::ceil(std::max(0.0, p.disturbance_start - 1e-12) / sample_time));
  auto nonzero = [](const Vector& v) { return v.size() > 0 && !v.isZero(0.0); };
  if (nonzero(p.input_disturbance)) {
    // y = C x + D u⁻ + d_y: the measurement sees the commanded input, not the disturbance.
    plant->add_disturbance(sim::DisturbanceSignal::step(p.input_disturbance, start), lm.B(),
                           Matrix::Zero(q, m));
  }
  if (nonzero(p.state_disturbance)) {
    plant->add_disturbance(sim::DisturbanceSignal::step(p.state_disturbance, start),
                           Matrix::Identity(n, n), Matrix::Zero(q, n));
  }
  if (nonzero(p.output_disturbance)) {
    plant->add_disturbance(sim::DisturbanceSignal::step(p.output_disturbance, start),
                           Matrix::Zero(n, q), Matrix::Identity(q, q));
  }
  if (nonzero(p.measurement_noise)) plant->set_measurement_noise(p.measurement_noise, p.seed);
  if (nonzero(p.process_noise)) plant->set_process_noise(p.process_noise, p.seed + 1);
  return plant;
}

json polygon_json(const std::string& name, const std::string& label, const sets::Polygon& p,
                  const std::string& style = "-") {
  json v = json::array();
  const Matrix& V = p.vertices();
  for (Index k = 0; k < V.cols(); ++k) v.push_back({V(0, k), V(1, k)});
  return {{"name", name}, {"label", label}, {"style", style}, {"vertices", v}};
}

std::string r_text(const Vector& r) {
  std::ostringstream os;
  for (Index i = 0; i < r.size(); ++i) os << (i ? "," : "") << r(i);
  return os.str();
}

}  // namespace

RunResult run_scenario(const Scenario& s, const sim::ProgressFn& progress) {
  Controller ctl;
  try {
    ctl = make_controller(s);
  } catch (...) {
    rethrow_located(s, "controller");
  }
  std::unique_ptr<estimation::OffsetFreeEstimator> estimator;
  if (s.estimator.enabled) {
    try {
      estimator = make_estimator(s);
    } catch (...) {
      rethrow_located(s, "estimator");
    }
  }
  std::unique_ptr<sim::LtiPlant> plant;
  mpc::Reference reference;
  try {
    plant = make_plant(s.plant, s.model.sample_time);
  } catch (...) {
    rethrow_located(s, "plant");
  }
  try {
    reference = to_reference(s.reference);
  } catch (...) {
    rethrow_located(s, "reference");
  }
  sim::ClosedLoopSettings cl;
  cl.steps = s.steps();
  cl.sample_time = s.model.sample_time;
  sim::ClosedLoop loop(*plant, *ctl.controller, std::move(reference), cl, estimator.get());
  loop.run(progress);
  RunResult out;
  out.trace = loop.take_trace();
  out.statistics = trace_statistics(out.trace, s.constraints);
  out.controller_json = ctl.facts.dump();
  return out;
}

void write_run(const std::filesystem::path& dir, const Scenario& s, const RunResult& run) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the directory (" + ec.message() + ")");
  write_trace_csv(dir / "trace.csv", run.trace);
  const json extra = {{"controller", json::parse(run.controller_json)}};
  write_summary_json(dir / "summary.json", s, run.statistics, extra.dump());
}

std::string compute_sets_json(const Scenario& s) {
  if (s.model.nx() < 2) {
    throw InvalidArgument("model",
                          "the sets are drawn in the (x1, x2) plane: expected nx >= 2, got " +
                              std::to_string(s.model.nx()));
  }
  if (s.controller.kind == ControllerKind::Target) {
    throw InvalidArgument("controller.kind",
                          "sets are computed for tracking_mpc and mpc_for_tracking, not target");
  }
  if (s.estimator.enabled) {
    // The sets are those of the nominal controller (d̂ = 0).
  }
  json out;
  out["kind"] = "sets";
  out["name"] = s.name;
  out["coordinates"] = {"x1", "x2"};
  out["sets"] = json::array();
  out["facts"] = json::array();
  const Vector& x0 = s.plant.x0;
  out["points"] = json::array({{{"label", "x0"}, {"x", detail::vec_json(x0)}}});
  try {
    const model::LinearModel lm = to_model(s.model);
    const mpc::Constraints z = to_constraints(s.constraints);
    bool terminal_done = false;
    for (const int N : s.sets.horizons) {
      const mpc::TrackingMpc ctl(lm, z, tracking_settings(s, N));
      for (const Vector& r : s.sets.references) {
        const std::string rs = r_text(r);
        if (!terminal_done && s.controller.terminal == TerminalKind::InvariantSet) {
          const sets::Polyhedron xf = ctl.terminal_set(r);
          json p = polygon_json("X_f(" + rs + ")", "X_f(r=" + rs + ")", xf.project_2d(0, 1), "--");
          p["facets"] = xf.num_constraints();
          out["sets"].push_back(p);
        }
        const std::string name = "X_" + std::to_string(N) + "(" + rs + ")";
        out["sets"].push_back(polygon_json(name, name, ctl.feasible_set(r, 0, 1)));
        out["facts"].push_back({{"set", name}, {"contains_x0", ctl.is_feasible(x0, r)}});
      }
      terminal_done = true;
    }
    if (s.controller.kind == ControllerKind::MpcForTracking) {
      const mpc::MpcForTracking ctl(lm, z, for_tracking_settings(s));
      const std::string name = "X_" + std::to_string(s.controller.N) + "^t";
      out["sets"].push_back(
          polygon_json(name, name + " (MPC for tracking)", ctl.feasible_set(0, 1)));
      out["facts"].push_back({{"set", name}, {"contains_x0", ctl.is_feasible(x0)}});
      out["sets"].push_back(
          polygon_json("Proj_x Gamma", "Proj_x Γ", ctl.terminal_projection(0, 1), "--"));
      out["sets"].push_back(
          polygon_json("Proj_x Z_s", "Proj_x Z_s", ctl.steady_state_projection(0, 1), ":"));
      if (s.controller.terminal == TerminalKind::InvariantSet) {
        out["invariant_set_rows"] = ctl.invariant_set().gamma.num_constraints();
        out["invariant_set_iterations"] = ctl.invariant_set().iterations;
      }
    }
  } catch (...) {
    rethrow_located(s, "controller");
  }
  return out.dump(2);
}

void write_sets_json(const std::filesystem::path& dir, const std::string& text) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the directory (" + ec.message() + ")");
  write_text_atomic(dir / "sets.json", text + "\n");
  write_text_atomic(dir / "summary.json", text + "\n");
}

std::string sets_summary_lines(const std::string& text) {
  const json j = json::parse(text);
  std::ostringstream os;
  for (const auto& s : j["sets"]) {
    os << s["name"].get<std::string>() << ": " << s["vertices"].size() << " vertices";
    for (const auto& f : j["facts"]) {
      if (f["set"] == s["name"])
        os << (f["contains_x0"].get<bool>() ? ", contains x0" : ", x0 outside");
    }
    os << "\n";
  }
  return os.str();
}

}  // namespace trackmpc::io
