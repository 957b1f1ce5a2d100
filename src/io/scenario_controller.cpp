// Scenario files, the controller section: one kind per controller of mpc/, read into its
// settings struct. See scenario_detail.hpp and docs/scenarios.md.
#include <algorithm>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "io/scenario_detail.hpp"

namespace trackmpc::io {
namespace detail {
namespace {

// The keys every controller kind shares: Q, R (the LQR / stage weights), lambda, target (the
// target calculator (5)) and solver (its QP settings, for the controller's QP and the target's).
void parse_common(const YamlReader& in, const YAML::Node& node, const std::string& path,
                  const Dims& d, Matrix& Q, Matrix& R, double& lambda, mpc::TargetSettings& target,
                  qp::QpSettings* qp, std::string& solver) {
  weight_at(in, node, path, "Q", d.nx, Q);
  weight_at(in, node, path, "R", d.nu, R);
  if (node["lambda"].IsDefined()) {
    const std::string p = YamlReader::join(path, "lambda");
    lambda = in.number(node["lambda"], p);
    if (!(lambda > 0 && lambda < 1)) {
      in.fail(node["lambda"], p, "expected a number in (0, 1), got " + node["lambda"].Scalar());
    }
  }
  if (node["target"].IsDefined()) {
    const std::string tp = YamlReader::join(path, "target");
    in.expect_map(node["target"], tp, {"Qs", "Rs"});
    weight_at(in, node["target"], tp, "Qs", d.ny, target.Q_s);
    weight_at(in, node["target"], tp, "Rs", d.nu, target.R_s);
  }
  if (!node["solver"].IsDefined()) return;
  const std::string sp = YamlReader::join(path, "solver");
  const YAML::Node s = node["solver"];
  in.expect_map(s, sp, {"kind", "max_iterations", "tolerance", "condensing", "coordinates"});
  if (s["kind"].IsDefined()) {
    const std::string kp = YamlReader::join(sp, "kind");
    solver = in.text(s["kind"], kp);
    const auto& names = solver_names();
    if (std::find(names.begin(), names.end(), solver) == names.end()) {
      std::string expected;
      for (const auto& n : names) expected += (expected.empty() ? "" : ", ") + n;
      in.fail(s["kind"], kp, "expected one of " + expected + ", got '" + solver + "'");
    }
  }
  auto apply = [&](auto&& set) {
    set(target.qp);
    if (qp) set(*qp);
  };
  if (s["max_iterations"].IsDefined()) {
    const std::string p = YamlReader::join(sp, "max_iterations");
    const int it = in.integer(s["max_iterations"], p);
    if (it < 1) in.fail(s["max_iterations"], p, "expected an integer >= 1");
    apply([&](qp::QpSettings& q) { q.max_iterations = it; });
  }
  if (s["tolerance"].IsDefined()) {
    const double tol = positive_at(in, s, sp, "tolerance");
    apply([&](qp::QpSettings& q) { q.tol_primal = q.tol_dual = q.tol_complementarity = tol; });
  }
}

template <typename Settings>
void parse_horizon(const YamlReader& in, const YAML::Node& node, const std::string& path,
                   Settings& s) {
  if (!node["N"].IsDefined()) return;
  const std::string p = YamlReader::join(path, "N");
  const int N = in.integer(node["N"], p);
  if (N < 1) in.fail(node["N"], p, "expected a horizon N >= 1, got " + std::to_string(N));
  s.horizon = N;
}

// V_O of (8) (theory.md A.3): kind and only the keys that kind uses.
void parse_offset_cost(const YamlReader& in, const YAML::Node& node, const std::string& path,
                       const Dims& d, mpc::MpcForTrackingSettings& s,
                       std::optional<double>& T_scale) {
  if (!node.IsDefined()) return;
  in.expect_map(node, path, {"kind", "T", "T_scale", "Qs", "Rs", "alpha"});
  if (node["kind"].IsDefined()) {
    s.offset = enum_choice(in, node["kind"], YamlReader::join(path, "kind"),
                           {mpc::OffsetCost::StateQuadratic, mpc::OffsetCost::OutputQuadratic,
                            mpc::OffsetCost::StateOneNorm, mpc::OffsetCost::StateInfNorm});
  }
  const std::string what = std::string("a '") + file_name(s.offset) + "' offset cost";
  switch (s.offset) {
    case mpc::OffsetCost::StateQuadratic:
      forbid_others(in, node, path, what, {"kind", "T", "T_scale"});
      break;
    case mpc::OffsetCost::OutputQuadratic:
      forbid_others(in, node, path, what, {"kind", "Qs", "Rs"});
      break;
    default: forbid_others(in, node, path, what, {"kind", "alpha"}); break;
  }
  if (node["T"].IsDefined() && node["T_scale"].IsDefined()) {
    in.fail(node["T_scale"], YamlReader::join(path, "T_scale"),
            "give either T or T_scale, not both");
  }
  weight_at(in, node, path, "T", d.nx, s.T);
  if (node["T_scale"].IsDefined()) T_scale = positive_at(in, node, path, "T_scale");
  weight_at(in, node, path, "Qs", d.ny, s.Q_s);
  weight_at(in, node, path, "Rs", d.nu, s.R_s);
  if (node["alpha"].IsDefined()) s.alpha = positive_at(in, node, path, "alpha");
}

// controller.solver.kind into the controller's settings.backend (`auto` keeps the library's
// default); the target + LQR controller has only its target QP, solved by the dense active set.
void set_backend(const YamlReader& in, const YAML::Node& node, const std::string& path,
                 const std::string& solver, qp::Backend* backend) {
  if (solver == "auto") return;
  const YAML::Node kind = node["solver"]["kind"];
  const std::string kp = YamlReader::join(YamlReader::join(path, "solver"), "kind");
  if (backend == nullptr) {
    if (solver != "dense_active_set") {
      in.fail(kind, kp,
              "a 'target' controller solves only its small target QP, with the dense active "
              "set: expected auto or dense_active_set, got '" +
                  solver + "'");
    }
    return;
  }
  if (!qp::from_string(solver, *backend)) in.fail(kind, kp, "unknown solver '" + solver + "'");
}

// controller.solver.condensing into settings.condensing (the two MPC controllers; `condensing`
// = nullptr: the other kinds, which have no condensed QP to choose for).
void set_condensing(const YamlReader& in, const YAML::Node& node, const std::string& path,
                    qp::Backend backend, qp::Condensing* condensing) {
  if (!node["solver"].IsDefined()) return;
  const YAML::Node c = node["solver"]["condensing"];
  if (!c.IsDefined()) return;
  const std::string cp = YamlReader::join(YamlReader::join(path, "solver"), "condensing");
  if (condensing == nullptr) {
    in.fail(c, cp,
            "condensing is a setting of the tracking_mpc and mpc_for_tracking controllers only");
  }
  const std::string given = in.text(c, cp);
  if (!qp::from_string(given, *condensing)) {
    in.fail(c, cp, "expected one of auto, plain, prestabilised, got '" + given + "'");
  }
  if (*condensing == qp::Condensing::Prestabilised && backend != qp::Backend::DenseActiveSet) {
    in.fail(c, cp,
            std::string("prestabilised condensing is for the dense_active_set solver, but "
                        "solver.kind is ") +
                qp::to_string(backend));
  }
}

// controller.solver.coordinates into settings.qp_coordinates (the MPC for tracking; nullptr:
// the other kinds, whose condensed QP has no terminal-state coordinates).
void set_coordinates(const YamlReader& in, const YAML::Node& node, const std::string& path,
                     mpc::QpCoordinates* coordinates) {
  if (!node["solver"].IsDefined()) return;
  const YAML::Node c = node["solver"]["coordinates"];
  if (!c.IsDefined()) return;
  const std::string cp = YamlReader::join(YamlReader::join(path, "solver"), "coordinates");
  if (coordinates == nullptr) {
    in.fail(c, cp, "coordinates is a setting of the mpc_for_tracking controller only");
  }
  *coordinates = enum_choice(
      in, c, cp,
      {mpc::QpCoordinates::Auto, mpc::QpCoordinates::Inputs, mpc::QpCoordinates::TerminalState});
}

// controller.preview: true (the horizon N), false (none) or the integer N itself (0: none);
// controller.Q_preview: the preview weight (p x p; the library checks it at set-up, the error
// located at this key). Read after N, so that `true` means this file's horizon.
template <class Settings>
void parse_preview(const YAML::Node& node, const std::string& path, const YamlReader& in,
                   const Dims& d, Settings& s) {
  weight_at(in, node, path, "Q_preview", d.ny, s.Q_preview);
  const YAML::Node v = node["preview"];
  if (!v.IsDefined()) return;
  const std::string p = YamlReader::join(path, "preview");
  bool flag = false;
  if (v.IsScalar() && YAML::convert<bool>::decode(v, flag)) {
    s.preview = flag ? s.horizon : 0;
    return;
  }
  double h = 0.0;
  const bool number = v.IsScalar() && YAML::convert<double>::decode(v, h);
  if (!number || (h != 0.0 && h != static_cast<double>(s.horizon))) {
    const std::string got = v.IsScalar()     ? "'" + v.Scalar() + "'"
                            : v.IsSequence() ? std::string("a list")
                                             : std::string("a map");
    in.fail(
        v, p,
        "expected true, false or the horizon N = " + std::to_string(s.horizon) + ", got " + got);
  }
  s.preview = static_cast<Index>(h);
}

// What the two MPC controllers' settings share: horizon, weights, λ, target, solver (backend),
// terminal and the preview (parse_preview). `none` reads for both (one name per mpc::TerminalKind);
// the MPC for tracking rejects it at set-up.
template <class Settings>
void parse_mpc(const YamlReader& in, const YAML::Node& node, const std::string& path, const Dims& d,
               Settings& s, std::string& solver) {
  parse_horizon(in, node, path, s);
  parse_common(in, node, path, d, s.Q, s.R, s.lambda, s.target, &s.qp, solver);
  set_backend(in, node, path, solver, &s.backend);
  set_condensing(in, node, path, s.backend, &s.condensing);
  if (node["terminal"].IsDefined()) {
    s.terminal = enum_choice(
        in, node["terminal"], YamlReader::join(path, "terminal"),
        {mpc::TerminalKind::InvariantSet, mpc::TerminalKind::Equality, mpc::TerminalKind::None});
  }
  parse_preview(node, path, in, d, s);
}

// The periodic and harmonic MPC (mpc/periodic_mpc.hpp, mpc/harmonic_mpc.hpp): horizon, the
// period T in samples (omitted: the periodic reference's, set in parse_root), the weights Q, R,
// S (offset cost V_p / V_h) and K (fallback gain), λ, the QP settings, and for the harmonic MPC
// the facets M of each cone's inner polygon. Their QP is solved by the dense active set.
template <class Settings>
Settings parse_periodic_controller(const YamlReader& in, const YAML::Node& node,
                                   const std::string& path, const Dims& d, Scenario& sc) {
  constexpr bool harmonic = std::is_same_v<Settings, mpc::HarmonicMpcSettings>;
  const std::string what =
      std::string("a '") + (harmonic ? "harmonic" : "periodic") + "_mpc_for_tracking' controller";
  std::vector<const char*> keys = {"kind",
                                   "N",
                                   "period",
                                   "Q",
                                   "R",
                                   "S",
                                   "K",
                                   "lambda",
                                   "solver",
                                   "outputs",
                                   "shift_warm_start",
                                   "regularisation",
                                   "tol_state"};
  if (harmonic) keys.push_back("facets");
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string k = it->first.Scalar();
    if (std::none_of(keys.begin(), keys.end(), [&](const char* m) { return k == m; })) {
      in.fail(it->first, YamlReader::join(path, k), "not a key of " + what);
    }
  }
  Settings s;
  parse_horizon(in, node, path, s);
  mpc::TargetSettings unused;  // these controllers have no target problem (5)
  parse_common(in, node, path, d, s.Q, s.R, s.lambda, unused, &s.qp, sc.solver);
  if (sc.solver != "auto" && sc.solver != "dense_active_set") {
    in.fail(node["solver"]["kind"], YamlReader::join(YamlReader::join(path, "solver"), "kind"),
            "the periodic and harmonic MPC solve their QP with the dense active set: expected "
            "auto or dense_active_set, got '" +
                sc.solver + "'");
  }
  set_condensing(in, node, path, qp::Backend::DenseActiveSet, nullptr);
  set_coordinates(in, node, path, nullptr);
  weight_at(in, node, path, "S", d.ny, s.S);
  if (node["K"].IsDefined()) {
    s.K = in.matrix(node["K"], YamlReader::join(path, "K"), d.nu, d.nx);
  }
  if (node["period"].IsDefined()) {
    const std::string pp = YamlReader::join(path, "period");
    const int T = in.integer(node["period"], pp);
    if (T < 1) in.fail(node["period"], pp, "expected a period T >= 1 (samples)");
    s.period = T;
  }
  if constexpr (harmonic) {
    if (node["facets"].IsDefined()) {
      const std::string fp = YamlReader::join(path, "facets");
      const int M = in.integer(node["facets"], fp);
      if (M < 0) in.fail(node["facets"], fp, "expected facets M >= 0 (0: the library's choice)");
      s.facets = M;
    }
  }
  if (node["shift_warm_start"].IsDefined()) {
    s.shift_warm_start =
        in.boolean(node["shift_warm_start"], YamlReader::join(path, "shift_warm_start"));
  }
  if (node["regularisation"].IsDefined()) {
    s.regularisation = positive_at(in, node, path, "regularisation");
  }
  if (node["tol_state"].IsDefined()) s.tol_state = positive_at(in, node, path, "tol_state");
  return s;
}

}  // namespace

void parse_controller(const YamlReader& in, const YAML::Node& node, const std::string& path,
                      const Dims& model_dims, Scenario& sc) {
  in.expect_map(node, path,
                {"kind", "N", "Q", "R", "terminal", "lambda", "offset_cost", "target", "solver",
                 "preview", "Q_preview", "outputs", "period", "S", "K", "facets",
                 "shift_warm_start", "regularisation", "tol_state"});
  // controller.outputs: the controlled outputs; the weights on outputs (Qs, Q_preview) and the
  // reference have their size.
  if (node["outputs"].IsDefined()) {
    sc.controlled_outputs =
        index_list(in, node["outputs"], YamlReader::join(path, "outputs"), model_dims.ny);
  }
  const Dims d{model_dims.nx, model_dims.nu, sc.controlled_size()};
  const std::string kind =
      in.choice(in.required(node, path, "kind"), YamlReader::join(path, "kind"),
                {"target", "tracking_mpc", "mpc_for_tracking", "periodic_mpc_for_tracking",
                 "harmonic_mpc_for_tracking"});
  const std::string what = "a '" + kind + "' controller";
  if (kind == "target") {
    forbid_others(in, node, path, what,
                  {"kind", "Q", "R", "lambda", "target", "solver", "outputs"});
    mpc::TargetLqrSettings s;
    parse_common(in, node, path, d, s.Q, s.R, s.lambda, s.target, nullptr, sc.solver);
    set_backend(in, node, path, sc.solver, nullptr);
    set_condensing(in, node, path, qp::Backend::DenseActiveSet, nullptr);
    set_coordinates(in, node, path, nullptr);
    sc.controller = s;
  } else if (kind == "tracking_mpc") {
    forbid_others(in, node, path, what,
                  {"kind", "N", "Q", "R", "terminal", "lambda", "target", "solver", "preview",
                   "Q_preview", "outputs"});
    mpc::TrackingMpcSettings s;
    parse_mpc(in, node, path, d, s, sc.solver);
    set_coordinates(in, node, path, nullptr);
    sc.controller = s;
  } else if (kind == "periodic_mpc_for_tracking") {
    sc.controller = parse_periodic_controller<mpc::PeriodicMpcSettings>(in, node, path, d, sc);
  } else if (kind == "harmonic_mpc_for_tracking") {
    sc.controller = parse_periodic_controller<mpc::HarmonicMpcSettings>(in, node, path, d, sc);
  } else {
    forbid_others(in, node, path, what,
                  {"kind", "N", "Q", "R", "terminal", "lambda", "offset_cost", "target", "solver",
                   "preview", "Q_preview", "outputs"});
    mpc::MpcForTrackingSettings s;
    parse_mpc(in, node, path, d, s, sc.solver);
    set_coordinates(in, node, path, &s.qp_coordinates);
    parse_offset_cost(in, node["offset_cost"], YamlReader::join(path, "offset_cost"), d, s,
                      sc.T_scale);
    sc.controller = s;
  }
}

}  // namespace detail

const char* to_string(ControllerKind kind) noexcept {
  switch (kind) {
    case ControllerKind::Target: return "target";
    case ControllerKind::TrackingMpc: return "tracking_mpc";
    case ControllerKind::MpcForTracking: return "mpc_for_tracking";
    case ControllerKind::PeriodicMpcForTracking: return "periodic_mpc_for_tracking";
    case ControllerKind::HarmonicMpcForTracking: return "harmonic_mpc_for_tracking";
  }
  return "unknown";
}

const char* file_name(mpc::OffsetCost kind) noexcept {
  switch (kind) {
    case mpc::OffsetCost::StateQuadratic: return "state_quadratic";
    case mpc::OffsetCost::OutputQuadratic: return "output_quadratic";
    case mpc::OffsetCost::StateOneNorm: return "state_one_norm";
    case mpc::OffsetCost::StateInfNorm: return "state_inf_norm";
  }
  return "unknown";
}

const char* file_name(mpc::TerminalKind kind) noexcept {
  switch (kind) {
    case mpc::TerminalKind::InvariantSet: return "invariant_set";
    case mpc::TerminalKind::Equality: return "equality";
    case mpc::TerminalKind::None: return "none";
  }
  return "unknown";
}

const char* file_name(mpc::QpCoordinates kind) noexcept {
  switch (kind) {
    case mpc::QpCoordinates::Auto: return "auto";
    case mpc::QpCoordinates::Inputs: return "inputs";
    case mpc::QpCoordinates::TerminalState: return "terminal_state";
  }
  return "unknown";
}

const std::vector<std::string>& solver_names() {
  static const std::vector<std::string> names = {"auto", "dense_active_set", "riccati_ipm",
                                                 "ocp_solver"};
  return names;
}

Index Scenario::horizon() const noexcept {
  switch (controller_kind()) {
    case ControllerKind::TrackingMpc: return std::get<mpc::TrackingMpcSettings>(controller).horizon;
    case ControllerKind::MpcForTracking:
      return std::get<mpc::MpcForTrackingSettings>(controller).horizon;
    case ControllerKind::PeriodicMpcForTracking:
      return std::get<mpc::PeriodicMpcSettings>(controller).horizon;
    case ControllerKind::HarmonicMpcForTracking:
      return std::get<mpc::HarmonicMpcSettings>(controller).horizon;
    case ControllerKind::Target: break;
  }
  return 0;
}

}  // namespace trackmpc::io
