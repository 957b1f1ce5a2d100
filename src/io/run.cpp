// Scenario -> controller + estimator + plant (one set-up, shared by check, run and sets) ->
// closed loop -> results; and the controller's sets.
#include "trackmpc/io/run.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <sstream>
#include <type_traits>
#include <variant>

#include "io/json_util.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/progress.hpp"
#include "trackmpc/estimation/offset_free_estimator.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/model/riccati.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/harmonic_mpc.hpp"
#include "trackmpc/mpc/mpc_for_tracking.hpp"
#include "trackmpc/mpc/periodic_mpc.hpp"
#include "trackmpc/mpc/target.hpp"
#include "trackmpc/mpc/target_lqr.hpp"
#include "trackmpc/mpc/tracking_mpc.hpp"
#include "trackmpc/sets/polyhedron.hpp"
#include "trackmpc/sim/plant.hpp"

namespace trackmpc::io {
namespace {

using nlohmann::json;

// ---- where the library's set-up errors belong in the file ----------------------------------

// The part of the scenario being set up when the library threw: it decides what the library's
// argument names ("settings.Q", "constraints.x_max", ...) mean in the file.
enum class Part { Target, Controller, Estimator, Plant, Loop };

const char* part_key(Part part) {
  switch (part) {
    case Part::Target: return "controller.target";
    case Part::Controller: return "controller";
    case Part::Estimator: return "estimator";
    case Part::Plant: return "plant";
    case Part::Loop: return "reference";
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
      {"Q", "controller.Q"},  // model::lqr, called for offset_cost.T_scale
      {"R", "controller.R"},
      {"settings.K", "controller"},
      {"settings.P", "controller"},
      {"K", "controller"},
      {"settings.lambda", "controller.lambda"},
      {"lambda", "controller.lambda"},
      {"settings.Q_s", "controller.offset_cost.Qs"},
      {"settings.R_s", "controller.offset_cost.Rs"},
      {"settings.alpha", "controller.offset_cost.alpha"},
      {"settings.terminal", "controller.terminal"},
      {"settings.preview", "controller.preview"},
      {"settings.Q_preview", "controller.Q_preview"},
      {"settings.S", "controller.S"},
      {"settings.period", "controller.period"},
      {"settings.facets", "controller.facets"},
      {"settings.regularisation", "controller.regularisation"},
      {"settings.tol_state", "controller.tol_state"},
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
  static const std::map<std::string, std::string> plant = {{"x0", "plant.x0"},
                                                           {"stddev", "plant.noise"}};
  static const std::map<std::string, std::string> loop = {{"reference", "reference"},
                                                          {"settings.steps", "duration"},
                                                          {"controller", "plant"},
                                                          {"estimator", "estimator"}};
  const std::map<std::string, std::string>* own = part == Part::Target       ? &target
                                                  : part == Part::Controller ? &controller
                                                  : part == Part::Estimator  ? &estimator
                                                  : part == Part::Plant      ? &plant
                                                                             : &loop;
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
// With controller.outputs, its rows of D_d (the controller tracks those outputs only).
estimation::DisturbanceModel disturbance_of(const Scenario& s) {
  if (!s.estimator.enabled) return {};
  estimation::DisturbanceModel d = s.estimator.disturbance;
  if (!s.controlled_outputs.empty()) {
    Matrix Dd(Index(s.controlled_outputs.size()), d.nd());
    for (Index i = 0; i < Dd.rows(); ++i)
      Dd.row(i) = d.Dd.row(s.controlled_outputs[std::size_t(i)]);
    d.Dd = Dd;
  }
  return d;
}

// The controller's model: the prediction model, with only the rows of C and D of
// controller.outputs when the file lists them.
model::LinearModel controller_model(const Scenario& s) {
  if (s.controlled_outputs.empty()) return s.model;
  const Index q = Index(s.controlled_outputs.size());
  Matrix C(q, s.model.n()), D(q, s.model.m());
  for (Index i = 0; i < q; ++i) {
    C.row(i) = s.model.C().row(s.controlled_outputs[std::size_t(i)]);
    D.row(i) = s.model.D().row(s.controlled_outputs[std::size_t(i)]);
  }
  return model::LinearModel(s.model.A(), s.model.B(), C, D, s.model.sample_time());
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
    mpc::SteadyStateTarget target(controller_model(s), s.constraints, t, disturbance_of(s));
    (void)target;
  });
}

template <class C>
void add_invariant_set_facts(const C& ctl, json& facts) {
  if (ctl.settings().terminal == mpc::TerminalKind::InvariantSet) {
    facts["invariant_set_rows"] = ctl.invariant_set().gamma.num_constraints();
    facts["invariant_set_iterations"] = ctl.invariant_set().iterations;
  }
}

// The periodic or harmonic MPC and its set-up facts (QP size, the regularisation added).
template <class Ctrl, class Settings>
std::unique_ptr<mpc::Controller> periodic_controller(const Scenario& s,
                                                     const model::LinearModel& cm,
                                                     const Settings& settings,
                                                     const estimation::DisturbanceModel& dm,
                                                     json& facts) {
  auto ctl = located(s, Part::Controller,
                     [&] { return std::make_unique<Ctrl>(cm, s.constraints, settings, dm); });
  facts["period"] = ctl->period();
  facts["qp_variables"] = ctl->qp_variables();
  facts["qp_constraints"] = ctl->qp_constraints();
  facts["regularisation"] = ctl->regularisation();
  return ctl;
}

// The limit cycle of a periodic or harmonic run (PeriodicStatistics), from the trace and the
// controller's last result.
template <class Ctrl>
std::optional<PeriodicStatistics> periodic_statistics(const Scenario& s, const sim::Trace& t,
                                                      const mpc::Controller* controller) {
  const auto* c = dynamic_cast<const Ctrl*>(controller);
  if (c == nullptr) return std::nullopt;
  PeriodicStatistics p;
  p.period = c->period();
  p.offset_cost = c->result().offset_cost;
  if constexpr (std::is_same_v<Ctrl, mpc::PeriodicMpcForTracking>) {
    p.y_r_last = c->result().y_r;
  } else {
    p.y_r_last = c->result().y_h;
  }
  p.qp_variables = c->qp_variables();
  p.qp_constraints = c->qp_constraints();
  const Index T = p.period, K = t.size();
  for (Index k = std::max<Index>(0, K - T); k < K; ++k) {
    for (Index i = 0; i < t.r.cols(); ++i) {
      const Index yi = s.controlled_outputs.empty() ? i : s.controlled_outputs[std::size_t(i)];
      p.max_abs_y_minus_y_r = std::max(p.max_abs_y_minus_y_r, std::abs(t.y(k, yi) - t.r_a(k, i)));
      p.max_abs_y_minus_r = std::max(p.max_abs_y_minus_r, std::abs(t.y(k, yi) - t.r(k, i)));
    }
    if (k >= T) {
      p.max_abs_x_k_plus_T_minus_x_k = std::max(
          p.max_abs_x_k_plus_T_minus_x_k, (t.x.row(k) - t.x.row(k - T)).cwiseAbs().maxCoeff());
    }
  }
  return p;
}

// The scenario's controller through the mpc::Controller interface, and its set-up facts.
std::unique_ptr<mpc::Controller> make_controller(const Scenario& s, json& facts) {
  const estimation::DisturbanceModel dm = disturbance_of(s);
  const model::LinearModel cm = controller_model(s);
  facts["kind"] = to_string(s.controller_kind());
  std::visit(
      [&](const auto& c) {
        using Settings = std::decay_t<decltype(c)>;
        if constexpr (!std::is_same_v<Settings, mpc::PeriodicMpcSettings> &&
                      !std::is_same_v<Settings, mpc::HarmonicMpcSettings>) {
          check_target(s, c);
        }
      },
      s.controller);
  if (const auto* p = std::get_if<mpc::PeriodicMpcSettings>(&s.controller)) {
    return periodic_controller<mpc::PeriodicMpcForTracking>(s, cm, *p, dm, facts);
  }
  if (const auto* h = std::get_if<mpc::HarmonicMpcSettings>(&s.controller)) {
    return periodic_controller<mpc::HarmonicMpcForTracking>(s, cm, *h, dm, facts);
  }
  if (const auto* t = std::get_if<mpc::TargetLqrSettings>(&s.controller)) {
    auto ctl = located(s, Part::Controller,
                       [&] { return std::make_unique<mpc::TargetLqr>(cm, s.constraints, *t, dm); });
    facts["K"] = detail::mat_json(ctl->K());
    facts["P"] = detail::mat_json(ctl->P());
    facts["n_theta"] = ctl->target().parametrisation().n_theta();
    return ctl;
  }
  if (const auto* t = std::get_if<mpc::TrackingMpcSettings>(&s.controller)) {
    auto ctl = located(s, Part::Controller, [&] {
      return std::make_unique<mpc::TrackingMpc>(cm, s.constraints, *t, dm);
    });
    facts["K"] = detail::mat_json(ctl->K());
    facts["P"] = detail::mat_json(ctl->P());
    facts["n_theta"] = ctl->target().parametrisation().n_theta();
    facts["condensing"] = qp::to_string(ctl->condensing());
    facts["backend"] = qp::to_string(ctl->backend());
    add_invariant_set_facts(*ctl, facts);
    return ctl;
  }
  const auto& m = std::get<mpc::MpcForTrackingSettings>(s.controller);
  auto ctl = located(s, Part::Controller, [&] {
    return std::make_unique<mpc::MpcForTracking>(cm, s.constraints, resolve_T_scale(s, m), dm);
  });
  facts["K"] = detail::mat_json(ctl->K());
  facts["P"] = detail::mat_json(ctl->P());
  facts["n_theta"] = ctl->parametrisation().n_theta();
  facts["qp_variables"] = ctl->qp_variables();
  facts["qp_constraints"] = ctl->qp_constraints();
  facts["condensing"] = qp::to_string(ctl->condensing());
  facts["backend"] = qp::to_string(ctl->backend());
  facts["qp_coordinates"] = file_name(ctl->qp_coordinates());
  add_invariant_set_facts(*ctl, facts);
  return ctl;
}

// The offset-free estimator of theory.md D: a steady-state Kalman filter (filter form) on the
// augmented model (10), started at the file's x0, d0 (when given).
std::unique_ptr<estimation::OffsetFreeEstimator> make_estimator(const Scenario& s) {
  const EstimatorConfig& e = s.estimator;
  auto est = located(s, Part::Estimator, [&] {
    return std::make_unique<estimation::OffsetFreeEstimator>(s.model, e.disturbance, e.kalman);
  });
  if (e.x0.size() > 0 || e.d0.size() > 0) {
    located(s, Part::Estimator, [&] {
      est->reset(e.x0.size() ? e.x0 : Vector(Vector::Zero(s.model.n())),
                 e.d0.size() ? e.d0 : Vector(Vector::Zero(e.disturbance.nd())));
    });
  }
  return est;
}

// The scenario's plant as a sim::LtiPlant: x⁺ = A x + B (u + d_u) + d_x + w,
// y = C x + D u⁻ + d_y + v, the constant disturbances acting from the first sample at
// or after disturbance_start, w and v seeded Gaussian noise.
// plant.kind: cstr: sim::CstrPlant started at its steady state plus plant.x0, the inlet flow
// stepping by inlet_flow_step·F0 from the first sample at or after disturbance.start.
std::unique_ptr<sim::Plant> make_cstr_plant(const Scenario& s) {
  const PlantSpec& p = s.plant;
  const CstrPlantSpec& c = *p.cstr;
  return located(s, Part::Plant, [&]() -> std::unique_ptr<sim::Plant> {
    auto plant = std::make_unique<sim::CstrPlant>(c.parameters, Vector(c.steady.x + p.x0),
                                                  s.model.sample_time());
    const auto start = static_cast<Index>(
        std::ceil(std::max(0.0, p.disturbance_start - 1e-12) / s.model.sample_time()));
    if (c.inlet_flow_step != 0.0) {
      plant->add_inlet_flow_disturbance(sim::DisturbanceSignal::step(
          Vector::Constant(1, c.inlet_flow_step * c.parameters.F0), start));
    }
    if (!p.measurement_noise.isZero(0.0)) {
      plant->set_measurement_noise(p.measurement_noise, p.seed);
    }
    return plant;
  });
}

std::unique_ptr<sim::Plant> make_plant(const Scenario& s) {
  if (s.plant.cstr) return make_cstr_plant(s);
  const PlantSpec& p = s.plant;
  const model::LinearModel& lm = p.model ? *p.model : s.model;
  return located(s, Part::Plant, [&]() -> std::unique_ptr<sim::Plant> {
    auto plant = std::make_unique<sim::LtiPlant>(lm, p.x0);
    const Index n = lm.n(), q = lm.p();
    const auto start = static_cast<Index>(
        std::ceil(std::max(0.0, p.disturbance_start - 1e-12) / lm.sample_time()));
    auto nonzero = [](const Vector& v) { return v.size() > 0 && !v.isZero(0.0); };
    if (nonzero(p.input_disturbance)) {
      // y = C x + D u⁻ + d_y: the measurement sees the commanded input, not the disturbance.
      plant->add_disturbance(sim::DisturbanceSignal::step(p.input_disturbance, start), lm.B(),
                             Matrix::Zero(q, lm.m()));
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
  });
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

namespace detail {

json periodic_json(const PeriodicStatistics& p) {
  return {{"period", p.period},
          {"limit_cycle_offset_cost", p.offset_cost},
          {"last_period_max_abs_y_minus_y_r", p.max_abs_y_minus_y_r},
          {"last_period_max_abs_y_minus_r", p.max_abs_y_minus_r},
          {"last_period_max_abs_x_k_plus_T_minus_x_k", p.max_abs_x_k_plus_T_minus_x_k},
          {"y_r_last", mat_json(p.y_r_last)},
          {"qp_variables", p.qp_variables},
          {"qp_constraints", p.qp_constraints}};
}

std::string periodic_line(const PeriodicStatistics& p, bool harmonic) {
  std::ostringstream os;
  os << "  limit cycle " << (harmonic ? "V_h" : "V_p") << " = " << p.offset_cost
     << ", last period max |y - y_r| = " << p.max_abs_y_minus_y_r
     << ", max |y - r| = " << p.max_abs_y_minus_r
     << ", |x(k+T) - x(k)| <= " << p.max_abs_x_k_plus_T_minus_x_k << "; QP " << p.qp_variables
     << " variables, " << p.qp_constraints << " rows\n";
  return os.str();
}

}  // namespace detail

SetUp set_up(const Scenario& s) {
  SetUp out;
  json facts;
  out.controller = make_controller(s, facts);
  out.controller_json = facts.dump();
  if (s.estimator.enabled) out.estimator = make_estimator(s);
  out.plant = make_plant(s);
  // The loop checks the reference against the controller's ny and the plant against the
  // controller (sizes), and allocates the trace.
  sim::ClosedLoopSettings cl;
  cl.steps = s.steps();
  cl.sample_time = s.model.sample_time();
  if (s.plant.cstr) {  // deviation variables around the reactor's steady state; y = x
    cl.x_op = s.plant.cstr->steady.x;
    cl.u_op = s.plant.cstr->steady.u;
    cl.y_op = s.plant.cstr->steady.x;
  }
  out.loop = located(s, Part::Loop, [&] {
    return std::make_unique<sim::ClosedLoop>(*out.plant, *out.controller, s.reference, cl,
                                             out.estimator.get());
  });
  return out;
}

RunResult run_scenario(const Scenario& s, const sim::ProgressFn& progress) {
  SetUp setup = set_up(s);
  setup.loop->run(progress);
  RunResult out;
  out.trace = setup.loop->take_trace();
  out.statistics = trace_statistics(out.trace, s.constraints, s.controlled_outputs);
  out.unmet = unmet_expectations(s.expect, out.statistics);
  out.controller_json = setup.controller_json;
  out.periodic =
      periodic_statistics<mpc::PeriodicMpcForTracking>(s, out.trace, setup.controller.get());
  if (!out.periodic) {
    out.periodic =
        periodic_statistics<mpc::HarmonicMpcForTracking>(s, out.trace, setup.controller.get());
  }
  // The settings as the library resolved them (empty weights filled in: Q, R, K, P, T, ...).
  out.resolved = s;
  if (auto* c = dynamic_cast<mpc::TrackingMpc*>(setup.controller.get())) {
    mpc::TrackingMpcSettings t = c->settings();
    t.target = c->target().settings();
    out.resolved->controller = t;
  } else if (auto* m = dynamic_cast<mpc::MpcForTracking*>(setup.controller.get())) {
    mpc::MpcForTrackingSettings t = m->settings();
    t.target = m->target().settings();
    out.resolved->controller = t;
  } else if (auto* p = dynamic_cast<mpc::PeriodicMpcForTracking*>(setup.controller.get())) {
    out.resolved->controller = p->settings();
  } else if (auto* h = dynamic_cast<mpc::HarmonicMpcForTracking*>(setup.controller.get())) {
    out.resolved->controller = h->settings();
  } else if (auto* l = dynamic_cast<mpc::TargetLqr*>(setup.controller.get())) {
    mpc::TargetLqrSettings t = l->settings();
    t.target = l->target().settings();
    out.resolved->controller = t;
  }
  return out;
}

void write_run(const std::filesystem::path& dir, const Scenario& s, const RunResult& run) {
  write_directory_atomic(dir,
                         [&](const std::filesystem::path& tmp) { write_run_files(tmp, s, run); });
}

void write_run_files(const std::filesystem::path& dir, const Scenario& s, const RunResult& run) {
  write_trace_csv(dir / "trace.csv", run.trace);
  json extra = {{"controller", json::parse(run.controller_json)},
                {"expectations_met", run.unmet.empty()},
                {"unmet_expectations", run.unmet}};
  if (run.periodic) extra["periodic"] = detail::periodic_json(*run.periodic);
  if (!s.variant.empty()) {
    extra["name"] = s.name + "/" + s.variant;
    extra["variant"] = {{"name", s.variant}, {"description", s.variant_description}};
  }
  write_summary_json(dir / "summary.json", run.resolved ? *run.resolved : s, run.statistics,
                     extra.dump());
}

std::string compute_sets_json(const Scenario& s) {
  // Valid scenarios whose sets this command cannot draw: set-up errors (exit code 4), at the key.
  auto refuse = [&](const std::string& key, const std::string& what) {
    const SourceLocation l = s.locate(key);
    throw SetUpError(s.file, l.line, l.column, key, what);
  };
  if (s.model.n() < 2) {
    refuse("model", "the sets are drawn in the (x1, x2) plane: expected nx >= 2, got " +
                        std::to_string(s.model.n()));
  }
  if (s.controller_kind() != ControllerKind::TrackingMpc &&
      s.controller_kind() != ControllerKind::MpcForTracking) {
    refuse("controller.kind", std::string("sets are computed for tracking_mpc and "
                                          "mpc_for_tracking, not ") +
                                  to_string(s.controller_kind()));
  }
  // The same set-up as run (every error located at its key); the sets are those of the
  // nominal controller (d̂ = 0).
  const SetUp setup = set_up(s);
  mpc::TrackingMpcSettings tracking;
  bool invariant = true;
  if (const auto* t = std::get_if<mpc::TrackingMpcSettings>(&s.controller)) {
    tracking = *t;
    // X_f(r) and X_N(r) do not depend on the cost: the preview (preview = N of the file's
    // horizon) is left out for the other horizons of sets.horizons.
    tracking.preview = 0;
    tracking.Q_preview = Matrix();
    invariant = t->terminal == mpc::TerminalKind::InvariantSet;
  } else {
    // X_f(r) and X_N(r) of the tracking MPC (6) with the MPC for tracking's weights.
    const auto& m = std::get<mpc::MpcForTrackingSettings>(s.controller);
    tracking.Q = m.Q;
    tracking.R = m.R;
    tracking.lambda = m.lambda;
    tracking.target = m.target;
    tracking.qp = m.qp;
    invariant = m.terminal == mpc::TerminalKind::InvariantSet;
    tracking.terminal = m.terminal;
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
    const mpc::TrackingMpc ctl = located(s, Part::Controller, [&] {
      return mpc::TrackingMpc(controller_model(s), s.constraints, tracking);
    });
    tracking.invariant_set = ctl.shared_invariant_set();  // Γ once for every horizon
    located(s, Part::Controller, [&] {
      for (const Vector& r : s.sets.references) {
        const std::string rs = r_text(r);
        if (!terminal_done && invariant) {
          const ProgressStage stage("X_f(" + rs + ")");
          const sets::Polyhedron xf = ctl.terminal_set(r);
          json p = polygon_json("X_f(" + rs + ")", "X_f(r=" + rs + ")", xf.project_2d(0, 1), "--");
          p["facets"] = xf.num_constraints();
          out["sets"].push_back(p);
        }
        const std::string name = "X_" + std::to_string(N) + "(" + rs + ")";
        const ProgressStage stage(name);
        out["sets"].push_back(polygon_json(name, name, ctl.feasible_set(r, 0, 1)));
        out["facts"].push_back({{"set", name}, {"contains_x0", ctl.is_feasible(x0, r)}});
      }
    });
    terminal_done = true;
  }
  if (const auto* ctl = dynamic_cast<const mpc::MpcForTracking*>(setup.controller.get())) {
    located(s, Part::Controller, [&] {
      const std::string name = "X_" + std::to_string(ctl->horizon()) + "^t";
      const ProgressStage stage(name + ", Proj_x Gamma, Proj_x Z_s");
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
  write_directory_atomic(dir, [&](const std::filesystem::path& tmp) {
    write_text_atomic(tmp / "sets.json", text + "\n");
    write_text_atomic(tmp / "summary.json", text + "\n");
  });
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
