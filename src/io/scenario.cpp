// Scenario files: YAML -> io::Scenario, i.e. straight into the library's settings structs.
// See docs/scenarios.md.
#include "trackmpc/io/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "io/csv_reader.hpp"
#include "io/yaml_reader.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::io {
namespace {

using detail::YamlReader;
constexpr double kInf = std::numeric_limits<double>::infinity();
// The longest run a scenario may ask for (the replanning loop has the same bound): beyond it
// the trace alone needs gigabytes, and a duration like 1e300 would overflow the step count.
constexpr double kMaxScenarioSteps = 1e7;

// Runs a library check or constructor and turns its InvalidArgument into a ParseError at the
// node; `rename` maps the library's argument name to the key path (empty: `path`).
template <typename F>
void checked(const YamlReader& in, const YAML::Node& node, const std::string& path, F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    std::string what = e.what();
    const std::string prefix = e.argument() + ": ";
    if (what.compare(0, prefix.size(), prefix) == 0) what = what.substr(prefix.size());
    in.fail(node, path, what);
  }
}

// A weight read at node[key] into `out` (n x n), leaving `out` as it is (the library's default)
// when the key is absent.
void weight_at(const YamlReader& in, const YAML::Node& map, const std::string& path,
               const char* key, Index n, Matrix& out) {
  if (!map[key].IsDefined()) return;
  out = in.weight(map[key], YamlReader::join(path, key), n);
}

double positive_at(const YamlReader& in, const YAML::Node& map, const std::string& path,
                   const char* key) {
  const std::string p = YamlReader::join(path, key);
  const double v = in.number(map[key], p);
  if (!(v > 0)) in.fail(map[key], p, "expected a positive number");
  return v;
}

// Rejects the keys of `node` (a map already checked by expect_map) that are not in `mine`:
// keys another kind uses are errors, not silently ignored.
void forbid_others(const YamlReader& in, const YAML::Node& node, const std::string& path,
                   const std::string& what, std::initializer_list<const char*> mine) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    const YAML::Node key = it->first;
    const std::string k = key.Scalar();
    const bool ok = std::any_of(mine.begin(), mine.end(), [&](const char* m) { return k == m; });
    if (!ok) in.fail(key, YamlReader::join(path, k), "not a key of " + what);
  }
}

struct ParsedModel {
  model::LinearModel model;
  std::optional<ContinuousModel> continuous;
};

// The model block: A, B (or Ac, Bc with sample_time, discretised by the library's
// zero-order hold), C (default I), D (default 0), all validated by model::LinearModel.
ParsedModel parse_model(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  in.expect_map(node, path, {"A", "B", "C", "D", "Ac", "Bc", "sample_time"});
  const bool discrete = node["A"].IsDefined() || node["B"].IsDefined();
  const bool continuous = node["Ac"].IsDefined() || node["Bc"].IsDefined();
  if (discrete && continuous) {
    in.fail(node[node["Ac"].IsDefined() ? "Ac" : "Bc"], YamlReader::join(path, "Ac"),
            "give either the discrete-time A, B or the continuous-time Ac, Bc, not both");
  }
  if (!discrete && !continuous) in.fail(node, path, "missing key 'A' (or 'Ac' with 'sample_time')");
  double sample_time = 1.0;
  if (node["sample_time"].IsDefined()) sample_time = positive_at(in, node, path, "sample_time");
  const char* a_key = continuous ? "Ac" : "A";
  const char* b_key = continuous ? "Bc" : "B";
  const std::string a_path = YamlReader::join(path, a_key);
  const YAML::Node a_node = in.required(node, path, a_key);
  const Matrix A = in.matrix(a_node, a_path, -1, -1);
  if (A.rows() != A.cols()) {
    in.fail(a_node, a_path, "expected a square matrix, got " + shape_string(A.rows(), A.cols()));
  }
  const Index n = A.rows();
  const Matrix B = in.matrix(in.required(node, path, b_key), YamlReader::join(path, b_key), n, -1);
  const Index nu = B.cols();
  const Matrix C = node["C"].IsDefined() ? in.matrix(node["C"], YamlReader::join(path, "C"), -1, n)
                                         : Matrix::Identity(n, n);
  Matrix D;  // empty: the library's D = 0
  if (node["D"].IsDefined()) D = in.matrix(node["D"], YamlReader::join(path, "D"), C.rows(), nu);
  if (continuous && !node["sample_time"].IsDefined()) {
    in.fail(node, path, "missing key 'sample_time' (needed to discretise Ac, Bc)");
  }
  std::optional<model::LinearModel> m;
  checked(in, a_node, a_path, [&] {
    m = continuous ? model::LinearModel::from_continuous(A, B, C, D, sample_time)
                   : model::LinearModel(A, B, C, D, sample_time);
  });
  ParsedModel out{*m, std::nullopt};
  if (continuous) out.continuous = ContinuousModel{A, B};
  return out;
}

void parse_box(const YamlReader& in, const YAML::Node& node, const std::string& path, Index size,
               Vector& lower, Vector& upper) {
  lower = Vector::Constant(size, -kInf);
  upper = Vector::Constant(size, kInf);
  if (!node.IsDefined()) return;
  in.expect_map(node, path, {"min", "max"});
  if (node["min"].IsDefined()) {
    lower = in.vector(node["min"], YamlReader::join(path, "min"), size, true, true);
  }
  if (node["max"].IsDefined()) {
    upper = in.vector(node["max"], YamlReader::join(path, "max"), size, true, true);
  }
  for (Index i = 0; i < size; ++i) {
    if (lower(i) > upper(i)) {
      in.fail(node, path,
              "expected min <= max, got min > max in component " + std::to_string(i + 1));
    }
  }
}

// Z of (2) as mpc::Constraints: the boxes (an omitted bound is ±inf, which the controllers
// reject at set-up: Z must be compact) and the polytopes stacked into H_x x + H_u u <= h.
mpc::Constraints parse_constraints(const YamlReader& in, const YAML::Node& node,
                                   const std::string& path, Index nx, Index nu) {
  mpc::Constraints c;
  c.H_x = Matrix::Zero(0, nx);
  c.H_u = Matrix::Zero(0, nu);
  c.h = Vector::Zero(0);
  if (node.IsDefined()) in.expect_map(node, path, {"x", "u", "polytopes"});
  parse_box(in, node.IsDefined() ? node["x"] : node, YamlReader::join(path, "x"), nx, c.x_min,
            c.x_max);
  parse_box(in, node.IsDefined() ? node["u"] : node, YamlReader::join(path, "u"), nu, c.u_min,
            c.u_max);
  if (!node.IsDefined() || !node["polytopes"].IsDefined()) return c;
  const YAML::Node list = node["polytopes"];
  const std::string lp = YamlReader::join(path, "polytopes");
  if (!list.IsSequence()) in.fail(list, lp, "expected a list of {over, H, h} maps");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string p = lp + "[" + std::to_string(i) + "]";
    const YAML::Node item = list[i];
    in.expect_map(item, p, {"over", "H", "h"});
    std::string over = "xu";
    if (item["over"].IsDefined()) {
      over = in.choice(item["over"], YamlReader::join(p, "over"), {"x", "u", "xu"});
    }
    const Index dim = over == "x" ? nx : over == "u" ? nu : nx + nu;
    const Matrix H = in.matrix(in.required(item, p, "H"), YamlReader::join(p, "H"), -1, dim);
    const Vector h =
        in.vector(in.required(item, p, "h"), YamlReader::join(p, "h"), H.rows(), false, true);
    const Index q = c.h.size(), r = H.rows();
    c.H_x.conservativeResize(q + r, nx);
    c.H_u.conservativeResize(q + r, nu);
    c.h.conservativeResize(q + r);
    c.H_x.bottomRows(r).setZero();
    c.H_u.bottomRows(r).setZero();
    if (over != "u") c.H_x.bottomRows(r) = H.leftCols(nx);
    if (over == "u") c.H_u.bottomRows(r) = H;
    if (over == "xu") c.H_u.bottomRows(r) = H.rightCols(nu);
    c.h.tail(r) = h;
  }
  return c;
}

// An enum read by its file name: the names are file_name(value) for every value of `values`.
template <typename E>
E enum_choice(const YamlReader& in, const YAML::Node& node, const std::string& path,
              std::initializer_list<E> values) {
  const std::string given = in.text(node, path);
  std::string expected;
  for (const E v : values) {
    if (given == file_name(v)) return v;
    expected += (expected.empty() ? "" : ", ") + std::string(file_name(v));
  }
  std::string hint;
  if (given == "one_norm" || given == "inf_norm")
    hint = " ('" + given + "' is now 'state_" + given + "')";
  in.fail(node, path, "expected one of " + expected + ", got '" + given + "'" + hint);
}

struct Dims {
  Index nx, nu, ny;
};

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
  in.expect_map(s, sp, {"kind", "max_iterations", "tolerance"});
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
  if (node["terminal"].IsDefined()) {
    s.terminal = enum_choice(
        in, node["terminal"], YamlReader::join(path, "terminal"),
        {mpc::TerminalKind::InvariantSet, mpc::TerminalKind::Equality, mpc::TerminalKind::None});
  }
  parse_preview(node, path, in, d, s);
}

void parse_controller(const YamlReader& in, const YAML::Node& node, const std::string& path,
                      const Dims& d, Scenario& sc) {
  in.expect_map(node, path,
                {"kind", "N", "Q", "R", "terminal", "lambda", "offset_cost", "target", "solver",
                 "preview", "Q_preview"});
  const std::string kind =
      in.choice(in.required(node, path, "kind"), YamlReader::join(path, "kind"),
                {"target", "tracking_mpc", "mpc_for_tracking"});
  const std::string what = "a '" + kind + "' controller";
  if (kind == "target") {
    forbid_others(in, node, path, what, {"kind", "Q", "R", "lambda", "target", "solver"});
    mpc::TargetLqrSettings s;
    parse_common(in, node, path, d, s.Q, s.R, s.lambda, s.target, nullptr, sc.solver);
    set_backend(in, node, path, sc.solver, nullptr);
    sc.controller = s;
  } else if (kind == "tracking_mpc") {
    forbid_others(
        in, node, path, what,
        {"kind", "N", "Q", "R", "terminal", "lambda", "target", "solver", "preview", "Q_preview"});
    mpc::TrackingMpcSettings s;
    parse_mpc(in, node, path, d, s, sc.solver);
    sc.controller = s;
  } else {
    mpc::MpcForTrackingSettings s;
    parse_mpc(in, node, path, d, s, sc.solver);
    parse_offset_cost(in, node["offset_cost"], YamlReader::join(path, "offset_cost"), d, s,
                      sc.T_scale);
    sc.controller = s;
  }
}

// The disturbance model (10): input (B_d = B, D_d = 0, the library's input_disturbance over
// every input), output (the library's output_disturbance) or custom Bd/Cd; the Kalman
// covariances (omitted: the library's defaults); the initial estimate; d_max.
EstimatorConfig parse_estimator(const YamlReader& in, const YAML::Node& node,
                                const std::string& path, const model::LinearModel& model) {
  EstimatorConfig e;
  const Index nx = model.n(), ny = model.p();
  if (!node.IsDefined()) return e;
  in.expect_map(node, path,
                {"kind", "disturbance", "Bd", "Cd", "Qx", "Qd", "Rv", "x0", "d0", "d_max"});
  const std::string kind = in.choice(in.required(node, path, "kind"),
                                     YamlReader::join(path, "kind"), {"none", "offset_free"});
  if (kind == "none") {
    forbid_others(in, node, path, "a 'none' estimator", {"kind"});
    return e;
  }
  e.enabled = true;
  const std::string dp = YamlReader::join(path, "disturbance");
  if (node["disturbance"].IsDefined()) {
    e.disturbance_kind = in.choice(node["disturbance"], dp, {"input", "output", "custom"});
  } else {
    e.disturbance_kind = node["Bd"].IsDefined() || node["Cd"].IsDefined() ? "custom" : "output";
  }
  if (e.disturbance_kind != "custom" && (node["Bd"].IsDefined() || node["Cd"].IsDefined())) {
    in.fail(
        node[node["Bd"].IsDefined() ? "Bd" : "Cd"], dp,
        "Bd/Cd are given, so the disturbance model is 'custom', not '" + e.disturbance_kind + "'");
  }
  if (e.disturbance_kind == "input") {
    std::vector<Index> all(static_cast<std::size_t>(model.m()));
    for (Index i = 0; i < model.m(); ++i) all[static_cast<std::size_t>(i)] = i;
    e.disturbance = estimation::input_disturbance(model, all);
  } else if (e.disturbance_kind == "output") {
    e.disturbance = estimation::output_disturbance(model);
  } else {
    const std::string bp = YamlReader::join(path, "Bd");
    const std::string cp = YamlReader::join(path, "Cd");
    if (node["Bd"].IsDefined()) {
      e.disturbance.Bd = in.matrix(node["Bd"], bp, nx, -1);
      e.disturbance.Dd = node["Cd"].IsDefined()
                             ? in.matrix(node["Cd"], cp, ny, e.disturbance.Bd.cols())
                             : Matrix::Zero(ny, e.disturbance.Bd.cols());
    } else if (node["Cd"].IsDefined()) {
      e.disturbance.Dd = in.matrix(node["Cd"], cp, ny, -1);
      e.disturbance.Bd = Matrix::Zero(nx, e.disturbance.Dd.cols());
    } else {
      in.fail(node, path, "missing key 'Bd' or 'Cd' (disturbance: custom)");
    }
  }
  const Index nd = e.disturbance.nd();
  weight_at(in, node, path, "Qx", nx, e.kalman.Qx);
  weight_at(in, node, path, "Qd", nd, e.kalman.Qd);
  weight_at(in, node, path, "Rv", ny, e.kalman.Rv);
  if (node["x0"].IsDefined()) e.x0 = in.vector(node["x0"], YamlReader::join(path, "x0"), nx);
  if (node["d0"].IsDefined()) e.d0 = in.vector(node["d0"], YamlReader::join(path, "d0"), nd);
  // |d_i| <= d_max_i, the box over which the MPC controllers' terminal set is computed; no
  // default (the controllers reject a disturbance model without it).
  if (node["d_max"].IsDefined()) {
    e.disturbance.d_max = in.vector(node["d_max"], YamlReader::join(path, "d_max"), nd);
  }
  return e;
}

PlantSpec parse_plant(const YamlReader& in, const YAML::Node& node, const std::string& path,
                      const model::LinearModel& model) {
  PlantSpec p;
  if (node.IsDefined()) {
    in.expect_map(node, path, {"model", "x0", "disturbance", "noise"});
    if (node["model"].IsDefined()) {
      const std::string mp = YamlReader::join(path, "model");
      ParsedModel pm = parse_model(in, node["model"], mp);
      auto same = [&](Index a, Index b, const char* what) {
        if (a != b) {
          in.fail(node["model"], mp,
                  std::string("expected the plant to have the prediction model's ") + what + " (" +
                      std::to_string(b) + "), got " + std::to_string(a));
        }
      };
      same(pm.model.n(), model.n(), "number of states");
      same(pm.model.m(), model.m(), "number of inputs");
      same(pm.model.p(), model.p(), "number of outputs");
      if (std::abs(pm.model.sample_time() - model.sample_time()) > 1e-12 * model.sample_time()) {
        in.fail(node["model"], mp, "expected the prediction model's sample_time");
      }
      p.model = pm.model;
      p.continuous = pm.continuous;
    }
  }
  const Index nx = model.n(), nu = model.m(), ny = model.p();
  p.x0 = Vector::Zero(nx);
  p.input_disturbance = Vector::Zero(nu);
  p.state_disturbance = Vector::Zero(nx);
  p.output_disturbance = Vector::Zero(ny);
  p.process_noise = Vector::Zero(nx);
  p.measurement_noise = Vector::Zero(ny);
  if (!node.IsDefined()) return p;
  if (node["x0"].IsDefined()) p.x0 = in.vector(node["x0"], YamlReader::join(path, "x0"), nx);
  if (node["disturbance"].IsDefined()) {
    const std::string dp = YamlReader::join(path, "disturbance");
    const YAML::Node d = node["disturbance"];
    in.expect_map(d, dp, {"input", "state", "output", "start"});
    if (d["input"].IsDefined()) {
      p.input_disturbance = in.vector(d["input"], YamlReader::join(dp, "input"), nu);
    }
    if (d["state"].IsDefined()) {
      p.state_disturbance = in.vector(d["state"], YamlReader::join(dp, "state"), nx);
    }
    if (d["output"].IsDefined()) {
      p.output_disturbance = in.vector(d["output"], YamlReader::join(dp, "output"), ny);
    }
    if (d["start"].IsDefined()) {
      p.disturbance_start = in.number(d["start"], YamlReader::join(dp, "start"));
    }
  }
  if (node["noise"].IsDefined()) {
    const std::string np = YamlReader::join(path, "noise");
    const YAML::Node n = node["noise"];
    in.expect_map(n, np, {"process", "measurement", "seed"});
    auto stddev = [&](const char* key, Index size, Vector& out) {
      if (!n[key].IsDefined()) return;
      const std::string kp = YamlReader::join(np, key);
      out = in.vector(n[key], kp, size, true);
      if ((out.array() < 0).any()) in.fail(n[key], kp, "expected standard deviations >= 0");
    };
    stddev("process", nx, p.process_noise);
    stddev("measurement", ny, p.measurement_noise);
    if (n["seed"].IsDefined()) {
      const std::string sp = YamlReader::join(np, "seed");
      const int seed = in.integer(n["seed"], sp);
      if (seed < 0) in.fail(n["seed"], sp, "expected an integer >= 0");
      p.seed = static_cast<unsigned>(seed);
    }
  }
  return p;
}

// r(t) as an mpc::Reference (validated by its factories); `csv_file` gets the CSV's path.
mpc::Reference parse_reference(const YamlReader& in, const YAML::Node& node,
                               const std::string& path, Index ny, const std::string& file,
                               std::string& csv_file) {
  in.expect_map(node, path,
                {"kind", "steps", "initial", "slope", "start", "offset", "amplitude", "period",
                 "phase", "file"});
  mpc::Reference r;
  std::vector<double> times;
  std::vector<Vector> values;
  const std::string kind =
      in.choice(in.required(node, path, "kind"), YamlReader::join(path, "kind"),
                {"piecewise_constant", "ramp", "sine", "csv"});
  const std::string what = "a '" + kind + "' reference";

  if (kind == "piecewise_constant") {
    forbid_others(in, node, path, what, {"kind", "steps"});
    const std::string sp = YamlReader::join(path, "steps");
    const YAML::Node steps = in.required(node, path, "steps");
    if (!steps.IsSequence() || steps.size() == 0) {
      in.fail(steps, sp, "expected a non-empty list of {time, value} maps");
    }
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const std::string ip = sp + "[" + std::to_string(i) + "]";
      in.expect_map(steps[i], ip, {"time", "value"});
      const double t = in.number(in.required(steps[i], ip, "time"), YamlReader::join(ip, "time"));
      if (!times.empty() && !(t > times.back())) {
        in.fail(steps[i]["time"], YamlReader::join(ip, "time"),
                "expected times in increasing order");
      }
      times.push_back(t);
      values.push_back(
          in.vector(in.required(steps[i], ip, "value"), YamlReader::join(ip, "value"), ny));
    }
    checked(in, steps, sp, [&] { r = mpc::Reference::piecewise(times, values); });
  } else if (kind == "ramp") {
    forbid_others(in, node, path, what, {"kind", "initial", "slope", "start"});
    const Vector initial =
        in.vector(in.required(node, path, "initial"), YamlReader::join(path, "initial"), ny);
    const Vector slope =
        in.vector(in.required(node, path, "slope"), YamlReader::join(path, "slope"), ny);
    const double start =
        node["start"].IsDefined() ? in.number(node["start"], YamlReader::join(path, "start")) : 0;
    checked(in, node, path, [&] { r = mpc::Reference::ramp(initial, slope, start); });
  } else if (kind == "sine") {
    forbid_others(in, node, path, what, {"kind", "offset", "amplitude", "period", "phase"});
    const Vector offset = node["offset"].IsDefined()
                              ? in.vector(node["offset"], YamlReader::join(path, "offset"), ny)
                              : Vector(Vector::Zero(ny));
    const Vector amplitude =
        in.vector(in.required(node, path, "amplitude"), YamlReader::join(path, "amplitude"), ny);
    const std::string pp = YamlReader::join(path, "period");
    const double period = in.number(in.required(node, path, "period"), pp);
    if (!(period > 0)) in.fail(node["period"], pp, "expected a positive number");
    const double phase =
        node["phase"].IsDefined() ? in.number(node["phase"], YamlReader::join(path, "phase")) : 0;
    checked(in, node, path, [&] { r = mpc::Reference::sine(offset, amplitude, period, phase); });
  } else {
    forbid_others(in, node, path, what, {"kind", "file"});
    const std::string fp = YamlReader::join(path, "file");
    const YAML::Node fnode = in.required(node, path, "file");
    std::filesystem::path csv = in.text(fnode, fp);
    if (csv.is_relative()) csv = std::filesystem::path(file).parent_path() / csv;
    csv_file = csv.lexically_normal().string();
    try {
      detail::read_reference_csv(csv_file, ny, times, values);
    } catch (const ParseError& e) {
      in.fail(fnode, fp, std::string("cannot use the reference file: ") + e.what());
    }
    checked(in, fnode, fp, [&] { r = mpc::Reference::piecewise(times, values); });
  }
  return r;
}

SetsSpec parse_sets(const YamlReader& in, const YAML::Node& node, const std::string& path, Index ny,
                    int N, std::vector<Vector> default_references) {
  SetsSpec s;
  s.in_file = node.IsDefined();
  if (node.IsDefined()) {
    in.expect_map(node, path, {"references", "horizons"});
    if (node["references"].IsDefined()) {
      const std::string rp = YamlReader::join(path, "references");
      const YAML::Node list = node["references"];
      if (!list.IsSequence() || list.size() == 0) in.fail(list, rp, "expected a non-empty list");
      for (std::size_t i = 0; i < list.size(); ++i) {
        s.references.push_back(in.vector(list[i], rp + "[" + std::to_string(i) + "]", ny));
      }
    }
    if (node["horizons"].IsDefined()) {
      const std::string hp = YamlReader::join(path, "horizons");
      const YAML::Node list = node["horizons"];
      if (!list.IsSequence() || list.size() == 0) in.fail(list, hp, "expected a non-empty list");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const int h = in.integer(list[i], hp + "[" + std::to_string(i) + "]");
        if (h < 1) in.fail(list[i], hp, "expected horizons >= 1");
        s.horizons.push_back(h);
      }
    }
  }
  if (s.references.empty()) s.references = std::move(default_references);
  if (s.horizons.empty()) s.horizons.push_back(N);
  return s;
}

Expectations parse_expect(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  Expectations e;
  if (!node.IsDefined()) return e;
  in.expect_map(node, path, {"failed_steps", "max_constraint_violation", "final_tracking_error"});
  if (node["failed_steps"].IsDefined()) {
    e.failed_steps =
        detail::parse_range(in, node["failed_steps"], YamlReader::join(path, "failed_steps"));
  }
  if (node["max_constraint_violation"].IsDefined()) {
    e.max_constraint_violation = detail::parse_range(
        in, node["max_constraint_violation"], YamlReader::join(path, "max_constraint_violation"));
  }
  if (node["final_tracking_error"].IsDefined()) {
    e.final_tracking_error = detail::parse_range(in, node["final_tracking_error"],
                                                 YamlReader::join(path, "final_tracking_error"));
  }
  return e;
}

}  // namespace

const char* to_string(ControllerKind kind) noexcept {
  switch (kind) {
    case ControllerKind::Target: return "target";
    case ControllerKind::TrackingMpc: return "tracking_mpc";
    case ControllerKind::MpcForTracking: return "mpc_for_tracking";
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
    case ControllerKind::Target: break;
  }
  return 0;
}

const char* Scenario::reference_kind() const noexcept {
  switch (reference.kind()) {
    case mpc::Reference::Kind::Constant:
    case mpc::Reference::Kind::Piecewise:
      return reference_file.empty() ? "piecewise_constant" : "csv";
    case mpc::Reference::Kind::Ramp: return "ramp";
    case mpc::Reference::Kind::Sine: return "sine";
    case mpc::Reference::Kind::Sampled: break;
  }
  return "sampled";
}

Index Scenario::steps() const {
  return static_cast<Index>(std::llround(duration / model.sample_time()));
}

SourceLocation Scenario::locate(const std::string& key_path) const {
  std::string p = key_path;
  while (true) {
    const auto it = locations.find(p);
    if (it != locations.end()) return it->second;
    if (p.empty()) return {};
    const auto cut = p.find_last_of(".[");
    p = cut == std::string::npos ? std::string() : p.substr(0, cut);
  }
}

void throw_at(const Scenario& scenario, const std::string& key_path, const std::string& what) {
  const SourceLocation loc = scenario.locate(key_path);
  throw ParseError(scenario.file, loc.line, loc.column, key_path + ": " + what);
}

namespace {

// One run's scenario from its root map: the file itself, or a variant completed with the file's
// sections (complete_with).
Scenario parse_root(const YamlReader& in, const YAML::Node& root, const std::string& file,
                    std::map<std::string, SourceLocation>& locations) {
  in.expect_map(root, "",
                {"name", "description", "model", "constraints", "controller", "estimator", "plant",
                 "reference", "duration", "sets", "expect", "variants"});
  locations[""] = {root.Mark().line + 1, root.Mark().column + 1};
  ParsedModel pm = parse_model(in, in.required(root, "", "model"), "model");
  Scenario s(std::move(pm.model));
  s.continuous = std::move(pm.continuous);
  s.file = file;
  s.name = root["name"].IsDefined() ? in.output_name(root["name"], "name")
                                    : std::filesystem::path(file).stem().string();
  if (root["description"].IsDefined()) s.description = in.text(root["description"], "description");
  const Dims d{s.model.n(), s.model.m(), s.model.p()};
  s.constraints = parse_constraints(in, root["constraints"], "constraints", d.nx, d.nu);
  parse_controller(in, in.required(root, "", "controller"), "controller", d, s);
  s.estimator = parse_estimator(in, root["estimator"], "estimator", s.model);
  s.plant = parse_plant(in, root["plant"], "plant", s.model);
  s.reference = parse_reference(in, in.required(root, "", "reference"), "reference", d.ny, file,
                                s.reference_file);
  const YAML::Node dn = in.required(root, "", "duration");
  s.duration = in.number(dn, "duration");
  if (!(s.duration > 0)) in.fail(dn, "duration", "expected a positive duration in seconds");
  if (s.duration / s.model.sample_time() > kMaxScenarioSteps) {
    std::ostringstream os;
    os << "expected at most " << kMaxScenarioSteps << " samples (one trace row each), got "
       << s.duration << " s = " << s.duration / s.model.sample_time() << " samples of "
       << s.model.sample_time() << " s";
    in.fail(dn, "duration", os.str());
  }
  if (s.steps() < 1) {
    in.fail(dn, "duration",
            "expected at least one sample period (sample_time " +
                std::to_string(s.model.sample_time()) + " s)");
  }
  // Default references of the sets: the values of a piecewise-constant schedule (not a CSV's).
  s.sets =
      parse_sets(in, root["sets"], "sets", d.ny, static_cast<int>(s.horizon()),
                 s.reference_file.empty() ? s.reference.distinct_values() : std::vector<Vector>());
  s.expect = parse_expect(in, root["expect"], "expect");
  return s;
}

// The keys a variant may set: everything but the model, the sets and other variants (the
// variants are runs of one system, compared in one state space).
constexpr std::initializer_list<const char*> kVariantKeys = {
    "name",  "description", "constraints", "controller", "estimator",
    "plant", "reference",   "duration",    "expect"};

// The `variants:` list: each item a name, a description and sections that replace or complete
// the file's own (detail::variant_roots).
std::vector<Scenario> parse_variants(const YamlReader& in, const YAML::Node& root,
                                     const std::string& file, const std::string& base_name) {
  std::vector<Scenario> out;
  for (const detail::VariantRoot& v : detail::variant_roots(in, root, kVariantKeys)) {
    std::map<std::string, SourceLocation> locations;
    YamlReader vin(file, &locations);
    Scenario s =
        detail::in_variant(v.name, [&] { return parse_root(vin, v.root, file, locations); });
    s.name = base_name;
    s.variant = v.name;
    s.variant_description = v.description;
    s.locations = std::move(locations);
    s.locations[""] = v.location;
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& file) {
  std::map<std::string, SourceLocation> locations;
  YamlReader in(file, &locations);
  const YAML::Node root = in.parse(text);
  if (!root.IsDefined() || root.IsNull()) {
    throw ParseError(file, 1, 1, "empty file: expected a scenario (model, controller, ...)");
  }
  Scenario s = parse_root(in, root, file, locations);
  s.variants = parse_variants(in, root, file, s.name);
  s.locations = std::move(locations);
  return s;
}

Scenario load_scenario(const std::filesystem::path& path) {
  return parse_scenario(detail::read_input_file(path), path.string());
}

}  // namespace trackmpc::io
