// Scenario -> controller + estimator + plant (one set-up, shared by check, run and sets) ->
// closed loop -> results; and the controller's sets.
#include "trackmpc/io/run.hpp"

#include <map>
#include <memory>
#include <random>
#include <sstream>

#include "io/json_util.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/estimation/offset_free_estimator.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/model/riccati.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/mpc_for_tracking.hpp"
#include "trackmpc/mpc/target.hpp"
#include "trackmpc/mpc/tracking_mpc.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::io {
namespace {

using nlohmann::json;

// ---- where the library's set-up errors belong in the file ----------------------------------

// The part of the scenario being set up when the library threw: it decides what the library's
// argument names ("settings.Q", "constraints.x_max", ...) mean in the file.
enum class Part { Target, Controller, Estimator, Plant };

const char* part_key(Part part) {
  switch (part) {
    case Part::Target: return "controller.target";
    case Part::Controller: return "controller";
    case Part::Estimator: return "estimator";
    case Part::Plant: return "plant";
  }
  return "";
}

// The file key of a library argument name, "" if the name is not known.
std::string file_key(const Scenario& s, Part part, const std::string& arg) {
  static const std::map<std::string, std::string> shared = {
      {"constraints", "constraints"},
      {"constraints.x_min", "constraints.x.min"},
      {"constraints.x_max", "constraints.x.max"},
      {"constraints.u_min", "constraints.u.min"},
      {"constraints.u_max", "constraints.u.max"},
      {"constraints.H_x", "constraints.polytopes"},
      {"constraints.H_u", "constraints.polytopes"},
      {"constraints.h", "constraints.polytopes"},
      {"constraints.center", "constraints"},
      {"disturbance", "estimator.disturbance"},
      {"disturbance.Bd", "estimator.Bd"},
      {"disturbance.Dd", "estimator.Cd"},
      {"disturbance.d_max", "estimator.d_max"},
      {"input_columns", "estimator.disturbance"},
      {"model", "model"},
      {"A", "model.A"},
      {"B", "model.B"},
      {"C", "model.C"},
      {"D", "model.D"},
  };
  static const std::map<std::string, std::string> controller = {
      {"settings.horizon", "controller.N"},
      {"settings.Q", "controller.Q"},
      {"settings.R", "controller.R"},
      {"settings.K", "controller"},
      {"settings.P", "controller"},
      {"K", "controller"},
      {"settings.lambda", "controller.lambda"},
      {"lambda", "controller.lambda"},
      {"settings.Q_s", "controller.offset_cost.Qs"},
      {"settings.R_s", "controller.offset_cost.Rs"},
      {"settings.alpha", "controller.offset_cost.alpha"},
  };
  static const std::map<std::string, std::string> target = {
      {"settings.Q_s", "controller.target.Qs"},
      {"settings.R_s", "controller.target.Rs"},
      {"settings.lambda", "controller.lambda"},
  };
  static const std::map<std::string, std::string> estimator = {
      {"settings.Qx", "estimator.Qx"}, {"settings.Qd", "estimator.Qd"},
      {"settings.Rv", "estimator.Rv"}, {"x", "estimator.x0"},
      {"d", "estimator.d0"},           {"model", "estimator"},
  };
  static const std::map<std::string, std::string> plant = {{"x0", "plant.x0"}};
  const std::map<std::string, std::string>* own = part == Part::Target       ? &target
                                                  : part == Part::Controller ? &controller
                                                  : part == Part::Estimator  ? &estimator
                                                                             : &plant;
  if (part == Part::Controller && arg == "settings.T") {
    return s.T_scale ? "controller.offset_cost.T_scale" : "controller.offset_cost.T";
  }
  if (arg.rfind("settings.qp", 0) == 0 || arg.rfind("settings.target.qp", 0) == 0) {
    return "controller.solver";
  }
  for (const auto* table : {own, &shared}) {
    const auto it = table->find(arg);
    if (it != table->end()) return it->second;
  }
  return "";
}

// Runs one step of the set-up and reports what the library throws at the file key it concerns:
// SetUpError "FILE:LINE:COLUMN: key: what" (the library's own words, without its argument name).
template <typename F>
auto located(const Scenario& s, Part part, F&& f) -> decltype(f()) {
  std::string key, what;
  try {
    return f();
  } catch (const ParseError&) {
    throw;
  } catch (const InvalidArgument& e) {
    key = file_key(s, part, e.argument());
    what = e.what();
    const std::string prefix = e.argument() + ": ";
    if (key.empty()) {
      key = part_key(part);  // an argument name this map does not know: keep it in the text
    } else if (what.compare(0, prefix.size(), prefix) == 0) {
      what = what.substr(prefix.size());
    }
  } catch (const Error& e) {
    key = part_key(part);
    what = e.what();
  }
  if (!s.has_key(key)) what += " (" + key + " is not in the file: the default applies)";
  const SourceLocation loc = s.locate(key);
  throw SetUpError(s.file, loc.line, loc.column, key, what);
}

// ---- controller, estimator and plant from the scenario --------------------------------------

// The scenario's disturbance model (empty when the estimator is off); the estimator ignores
// d_max, the MPC controllers need it for their terminal set.
estimation::DisturbanceModel disturbance_of(const Scenario& s) {
  return s.estimator.enabled ? s.estimator.disturbance : estimation::DisturbanceModel{};
}

// offset_cost.T_scale: T = T_scale·P with P the LQR Riccati solution of (Q, R), the
// controller's own terminal cost.
mpc::MpcForTrackingSettings resolve_T_scale(const Scenario& s, mpc::MpcForTrackingSettings m) {
  if (!s.T_scale) return m;
  const Matrix Q = m.Q.size() ? m.Q : Matrix::Identity(s.model.n(), s.model.n());
  const Matrix R = m.R.size() ? m.R : Matrix::Identity(s.model.m(), s.model.m());
  m.T = *s.T_scale * model::lqr(s.model.A(), s.model.B(), Q, R).P;
  return m;
}

// The target of (5) the controller will build, set up on its own first so that its errors are
// told apart from the controller's (both name "settings.Q_s").
template <typename Settings>
void check_target(const Scenario& s, const Settings& c) {
  mpc::TargetSettings t = c.target;
  t.lambda = c.lambda;
  located(s, Part::Target, [&] {
    mpc::SteadyStateTarget target(s.model, s.constraints, t, disturbance_of(s));
    (void)target;
  });
}

// The controller as a sim::ControlFn and its set-up facts; the callable owns the controller.
struct Controller {
  sim::ControlFn control;
  json facts;
  std::shared_ptr<mpc::TrackingMpc> tracking_mpc;
  std::shared_ptr<mpc::MpcForTracking> mpc_for_tracking;
};

Controller make_target_lqr(const Scenario& s, const TargetLqrSettings& c) {
  const estimation::DisturbanceModel dm = disturbance_of(s);
  const bool with_d = dm.nd() > 0;
  // The two-layer scheme without an MPC: the target (5) and the LQR law around it,
  // u = u_s + K(x − x_s), clipped to the input box.
  auto target = located(s, Part::Target, [&] {
    return std::make_shared<mpc::SteadyStateTarget>(s.model, s.constraints, c.target, dm);
  });
  const model::LqrResult l = located(s, Part::Controller, [&] {
    const Matrix Q = c.Q.size() ? c.Q : Matrix::Identity(s.model.n(), s.model.n());
    const Matrix R = c.R.size() ? c.R : Matrix::Identity(s.model.m(), s.model.m());
    check_positive_definite(Q, "settings.Q");
    check_positive_definite(R, "settings.R");
    return model::lqr(s.model.A(), s.model.B(), Q, R);
  });
  struct State {
    Matrix K;
    Vector u_min, u_max, x_s, u_s, e;
  };
  auto st = std::make_shared<State>();
  st->K = l.K;
  st->u_min = s.constraints.u_min;
  st->u_max = s.constraints.u_max;
  st->x_s = Vector::Zero(s.model.n());
  st->u_s = Vector::Zero(s.model.m());
  st->e = Vector::Zero(s.model.n());
  Controller out;
  out.facts["kind"] = to_string(s.controller_kind());
  out.facts["K"] = detail::mat_json(l.K);
  out.facts["P"] = detail::mat_json(l.P);
  out.facts["n_theta"] = target->parametrisation().n_theta();
  out.control = [target, st, with_d](VectorCRef x, VectorCRef d, VectorCRef r, VectorRef u,
                                     sim::StepInfo& info) {
    const mpc::TargetResult& res = with_d ? target->solve(r, d) : target->solve(r);
    if (is_success(res.status)) {
      st->x_s = res.x_s;
      st->u_s = res.u_s;
      info.y_artificial = res.y_s;
      info.cost = res.cost;
    }
    info.iterations = res.iterations;
    st->e = x - st->x_s;
    u = st->u_s;
    u.noalias() += st->K * st->e;
    u = u.cwiseMax(st->u_min).cwiseMin(st->u_max);
    return res.status;
  };
  return out;
}

Controller make_tracking_mpc(const Scenario& s, const mpc::TrackingMpcSettings& c) {
  check_target(s, c);
  const estimation::DisturbanceModel dm = disturbance_of(s);
  const bool with_d = dm.nd() > 0;
  Controller out;
  auto ctl = located(s, Part::Controller, [&] {
    return std::make_shared<mpc::TrackingMpc>(s.model, s.constraints, c, dm);
  });
  out.tracking_mpc = ctl;
  out.facts["kind"] = to_string(s.controller_kind());
  out.facts["K"] = detail::mat_json(ctl->K());
  out.facts["P"] = detail::mat_json(ctl->P());
  out.facts["n_theta"] = ctl->target().parametrisation().n_theta();
  if (c.terminal == mpc::TerminalKind::InvariantSet) {
    out.facts["invariant_set_rows"] = ctl->invariant_set().gamma.num_constraints();
    out.facts["invariant_set_iterations"] = ctl->invariant_set().iterations;
  }
  out.control = [ctl, with_d](VectorCRef x, VectorCRef d, VectorCRef r, VectorRef u,
                              sim::StepInfo& info) {
    const mpc::TrackingMpcResult& res = with_d ? ctl->control(x, r, d) : ctl->control(x, r);
    u = res.u;
    info.y_artificial = ctl->target().result().y_s;
    info.cost = res.cost;
    info.iterations = res.qp_iterations;
    return res.status;
  };
  return out;
}

Controller make_mpc_for_tracking(const Scenario& s, const mpc::MpcForTrackingSettings& settings) {
  check_target(s, settings);
  const estimation::DisturbanceModel dm = disturbance_of(s);
  const bool with_d = dm.nd() > 0;
  Controller out;
  auto ctl = located(s, Part::Controller, [&] {
    return std::make_shared<mpc::MpcForTracking>(s.model, s.constraints,
                                                 resolve_T_scale(s, settings), dm);
  });
  out.mpc_for_tracking = ctl;
  out.facts["kind"] = to_string(s.controller_kind());
  out.facts["K"] = detail::mat_json(ctl->K());
  out.facts["P"] = detail::mat_json(ctl->P());
  out.facts["n_theta"] = ctl->parametrisation().n_theta();
  out.facts["qp_variables"] = ctl->qp_variables();
  out.facts["qp_constraints"] = ctl->qp_constraints();
  if (settings.terminal == mpc::TrackingTerminal::InvariantSet) {
    out.facts["invariant_set_rows"] = ctl->invariant_set().gamma.num_constraints();
    out.facts["invariant_set_iterations"] = ctl->invariant_set().iterations;
  }
  out.control = [ctl, with_d](VectorCRef x, VectorCRef d, VectorCRef r, VectorRef u,
                              sim::StepInfo& info) {
    const mpc::MpcForTrackingResult& res = with_d ? ctl->control(x, r, d) : ctl->control(x, r);
    u = res.u;
    info.y_artificial = res.r_a;
    info.cost = res.cost;
    info.iterations = res.qp_iterations;
    return res.status;
  };
  return out;
}

Controller make_controller(const Scenario& s) {
  switch (s.controller_kind()) {
    case ControllerKind::Target:
      return make_target_lqr(s, std::get<TargetLqrSettings>(s.controller));
    case ControllerKind::TrackingMpc:
      return make_tracking_mpc(s, std::get<mpc::TrackingMpcSettings>(s.controller));
    case ControllerKind::MpcForTracking: break;
  }
  return make_mpc_for_tracking(s, std::get<mpc::MpcForTrackingSettings>(s.controller));
}

// The offset-free estimator of theory.md D: a steady-state Kalman filter (filter form) on the
// augmented model (10), started at the file's x0, d0.
sim::EstimateFn make_estimator(const Scenario& s) {
  const EstimatorConfig& e = s.estimator;
  auto est = located(s, Part::Estimator, [&] {
    return std::make_shared<estimation::OffsetFreeEstimator>(s.model, e.disturbance, e.kalman);
  });
  if (e.x0.size() > 0 || e.d0.size() > 0) {
    located(s, Part::Estimator, [&] {
      est->reset(e.x0.size() ? e.x0 : Vector(Vector::Zero(s.model.n())),
                 e.d0.size() ? e.d0 : Vector(Vector::Zero(e.disturbance.nd())));
    });
  }
  return [est](VectorCRef y, VectorCRef u_prev, VectorRef x_hat, VectorRef d_hat) {
    const Status st = est->update(u_prev, y);
    x_hat = est->x_hat();
    d_hat = est->d_hat();
    return st;
  };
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

// The scenario's plant: x⁺ = A x + B (u + d_u) + d_x + w, y = C x + D u⁻ + d_y + v, where
// d_u, d_x, d_y are the constant disturbances (acting from disturbance_start on), w, v
// zero-mean Gaussian with the given standard deviations (seeded: reproducible), and u⁻ the
// input of the previous sample (the measurement precedes the new input).
sim::PlantFns make_plant(const Scenario& s) {
  const PlantSpec& p = s.plant;
  const model::LinearModel& m = p.model ? *p.model : s.model;
  const double sample_time = s.model.sample_time();
  struct State {
    Matrix A, B, C, D;
    Vector x, u_prev, du, dx, dy, w_std, v_std, tmp;
    double t = 0.0, start = 0.0, Ts = 1.0;
    std::mt19937_64 rng;
    std::normal_distribution<double> normal{0.0, 1.0};
  };
  auto st = std::make_shared<State>();
  st->A = m.A();
  st->B = m.B();
  st->C = m.C();
  st->D = m.D();
  st->x = p.x0;
  st->u_prev = Vector::Zero(m.m());
  st->du = p.input_disturbance;
  st->dx = p.state_disturbance;
  st->dy = p.output_disturbance;
  st->w_std = p.process_noise;
  st->v_std = p.measurement_noise;
  st->tmp = Vector::Zero(m.m());
  st->start = p.disturbance_start;
  st->Ts = sample_time;
  st->rng.seed(p.seed);
  sim::PlantFns f;
  f.nx = m.n();
  f.nu = m.m();
  f.ny = m.p();
  f.state = [st](VectorRef x) { x = st->x; };
  f.measure = [st](VectorRef y) {
    y.noalias() = st->C * st->x;
    y.noalias() += st->D * st->u_prev;
    if (st->t >= st->start - 1e-12) y += st->dy;
    for (Index i = 0; i < y.size(); ++i) {
      if (st->v_std(i) > 0) y(i) += st->v_std(i) * st->normal(st->rng);
    }
  };
  f.step = [st](VectorCRef u) {
    const bool on = st->t >= st->start - 1e-12;
    st->tmp = u;
    if (on) st->tmp += st->du;
    Vector& x = st->x;
    // x⁺ = A x + B (u + d_u) + d_x + w; A x is formed in place through a lazy product.
    x = (st->A * x).eval();
    x.noalias() += st->B * st->tmp;
    if (on) x += st->dx;
    for (Index i = 0; i < x.size(); ++i) {
      if (st->w_std(i) > 0) x(i) += st->w_std(i) * st->normal(st->rng);
    }
    st->u_prev = u;
    st->t += st->Ts;
  };
  return f;
}

// The one place that turns a scenario into controller + estimator + plant + reference: what
// check_scenario, run_scenario and compute_sets_json all do first.
struct Loop {
  Controller controller;
  sim::EstimateFn estimate;
  sim::PlantFns plant;
  sim::ReferenceFn reference;
};

Loop set_up_loop(const Scenario& s) {
  Loop loop;
  loop.controller = make_controller(s);
  if (s.estimator.enabled) loop.estimate = make_estimator(s);
  loop.plant = make_plant(s);
  const ReferenceSpec reference = s.reference;
  loop.reference = [reference](double t, VectorRef r) { reference_at(reference, t, r); };
  return loop;
}

}  // namespace

void check_scenario(const Scenario& s) {
  (void)set_up_loop(s);
}

RunResult run_scenario(const Scenario& s, const sim::ProgressFn& progress) {
  Loop l = set_up_loop(s);
  const bool with_estimator = static_cast<bool>(l.estimate);
  sim::ClosedLoop loop(std::move(l.plant), l.controller.control, l.reference, l.estimate,
                       with_estimator ? s.model.n() : 0,
                       with_estimator ? s.estimator.disturbance.nd() : 0);
  RunResult out;
  out.trace = loop.run(s.steps(), s.model.sample_time(), progress);
  out.statistics = trace_statistics(out.trace, s.constraints);
  out.controller_json = l.controller.facts.dump();
  // The settings as the library resolved them (empty weights filled in: Q, R, K, P, T, ...).
  out.resolved = s;
  if (const auto& c = l.controller.tracking_mpc) {
    mpc::TrackingMpcSettings t = c->settings();
    t.target = c->target().settings();
    out.resolved->controller = t;
  } else if (const auto& m = l.controller.mpc_for_tracking) {
    mpc::MpcForTrackingSettings t = m->settings();
    t.target = m->target().settings();
    out.resolved->controller = t;
  }
  return out;
}

void write_run(const std::filesystem::path& dir, const Scenario& s, const RunResult& run) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the directory (" + ec.message() + ")");
  write_trace_csv(dir / "trace.csv", run.trace);
  const json extra = {{"controller", json::parse(run.controller_json)}};
  write_summary_json(dir / "summary.json", run.resolved ? *run.resolved : s, run.statistics,
                     extra.dump());
}

std::string compute_sets_json(const Scenario& s) {
  if (s.model.n() < 2) {
    throw_at(s, "model",
             "the sets are drawn in the (x1, x2) plane: expected nx >= 2, got " +
                 std::to_string(s.model.n()));
  }
  if (s.controller_kind() == ControllerKind::Target) {
    throw_at(s, "controller.kind",
             "sets are computed for tracking_mpc and mpc_for_tracking, not target");
  }
  // The same set-up as run (every error located at its key); the sets are those of the
  // nominal controller (d̂ = 0).
  const Loop loop = set_up_loop(s);
  mpc::TrackingMpcSettings tracking;
  bool invariant = true;
  if (const auto* t = std::get_if<mpc::TrackingMpcSettings>(&s.controller)) {
    tracking = *t;
    invariant = t->terminal == mpc::TerminalKind::InvariantSet;
  } else {
    // X_f(r) and X_N(r) of the tracking MPC (6) with the MPC for tracking's weights.
    const auto& m = std::get<mpc::MpcForTrackingSettings>(s.controller);
    tracking.Q = m.Q;
    tracking.R = m.R;
    tracking.lambda = m.lambda;
    tracking.target = m.target;
    tracking.qp = m.qp;
    invariant = m.terminal == mpc::TrackingTerminal::InvariantSet;
    tracking.terminal = invariant ? mpc::TerminalKind::InvariantSet : mpc::TerminalKind::Equality;
  }
  json out;
  out["kind"] = "sets";
  out["name"] = s.name;
  out["coordinates"] = {"x1", "x2"};
  out["sets"] = json::array();
  out["facts"] = json::array();
  const Vector& x0 = s.plant.x0;
  out["points"] = json::array({{{"label", "x0"}, {"x", detail::vec_json(x0)}}});
  bool terminal_done = false;
  for (const int N : s.sets.horizons) {
    tracking.horizon = N;
    const mpc::TrackingMpc ctl = located(
        s, Part::Controller, [&] { return mpc::TrackingMpc(s.model, s.constraints, tracking); });
    located(s, Part::Controller, [&] {
      for (const Vector& r : s.sets.references) {
        const std::string rs = r_text(r);
        if (!terminal_done && invariant) {
          const sets::Polyhedron xf = ctl.terminal_set(r);
          json p = polygon_json("X_f(" + rs + ")", "X_f(r=" + rs + ")", xf.project_2d(0, 1), "--");
          p["facets"] = xf.num_constraints();
          out["sets"].push_back(p);
        }
        const std::string name = "X_" + std::to_string(N) + "(" + rs + ")";
        out["sets"].push_back(polygon_json(name, name, ctl.feasible_set(r, 0, 1)));
        out["facts"].push_back({{"set", name}, {"contains_x0", ctl.is_feasible(x0, r)}});
      }
    });
    terminal_done = true;
  }
  if (const auto& ctl = loop.controller.mpc_for_tracking) {
    located(s, Part::Controller, [&] {
      const std::string name = "X_" + std::to_string(ctl->horizon()) + "^t";
      out["sets"].push_back(
          polygon_json(name, name + " (MPC for tracking)", ctl->feasible_set(0, 1)));
      out["facts"].push_back({{"set", name}, {"contains_x0", ctl->is_feasible(x0)}});
      out["sets"].push_back(
          polygon_json("Proj_x Gamma", "Proj_x Γ", ctl->terminal_projection(0, 1), "--"));
      out["sets"].push_back(
          polygon_json("Proj_x Z_s", "Proj_x Z_s", ctl->steady_state_projection(0, 1), ":"));
      if (invariant) {
        out["invariant_set_rows"] = ctl->invariant_set().gamma.num_constraints();
        out["invariant_set_iterations"] = ctl->invariant_set().iterations;
      }
    });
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
