// Scenario files: YAML -> io::Scenario (plain, validated structs). See docs/scenarios.md.
#include "trackmpc/io/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <unsupported/Eigen/MatrixFunctions>

#include "io/csv_reader.hpp"
#include "io/yaml_reader.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::io {
namespace {

using detail::YamlReader;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Runs a library check (check_positive_definite, ...) and turns its InvalidArgument into a
// ParseError at the node.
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

// Zero-order hold: exp([[Ac, Bc], [0, 0]]·Ts) = [[A, B], [0, I]] (e.g. Franklin, Powell &
// Workman, Digital Control of Dynamic Systems, §4.3.3).
void discretise_zoh(ModelSpec& m) {
  const Index n = m.Ac.rows();
  const Index k = m.Bc.cols();
  Matrix M = Matrix::Zero(n + k, n + k);
  M.topLeftCorner(n, n) = m.Ac * m.sample_time;
  M.topRightCorner(n, k) = m.Bc * m.sample_time;
  const Matrix E = M.exp();
  m.A = E.topLeftCorner(n, n);
  m.B = E.topRightCorner(n, k);
}

ModelSpec parse_model(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  in.expect_map(node, path, {"A", "B", "C", "D", "Ac", "Bc", "sample_time"});
  ModelSpec m;
  const bool discrete = node["A"].IsDefined() || node["B"].IsDefined();
  const bool continuous = node["Ac"].IsDefined() || node["Bc"].IsDefined();
  if (discrete && continuous) {
    in.fail(node[node["Ac"].IsDefined() ? "Ac" : "Bc"], YamlReader::join(path, "Ac"),
            "give either the discrete-time A, B or the continuous-time Ac, Bc, not both");
  }
  if (!discrete && !continuous) in.fail(node, path, "missing key 'A' (or 'Ac' with 'sample_time')");
  if (node["sample_time"].IsDefined()) {
    const std::string p = YamlReader::join(path, "sample_time");
    m.sample_time = in.number(node["sample_time"], p);
    if (!(m.sample_time > 0)) in.fail(node["sample_time"], p, "expected a positive number");
  }
  const char* a_key = continuous ? "Ac" : "A";
  const char* b_key = continuous ? "Bc" : "B";
  const std::string a_path = YamlReader::join(path, a_key);
  const std::string b_path = YamlReader::join(path, b_key);
  const YAML::Node a_node = in.required(node, path, a_key);
  Matrix A = in.matrix(a_node, a_path, -1, -1);
  if (A.rows() != A.cols()) {
    in.fail(a_node, a_path, "expected a square matrix, got " + shape_string(A.rows(), A.cols()));
  }
  const Index n = A.rows();
  const Matrix B = in.matrix(in.required(node, path, b_key), b_path, n, -1);
  if (continuous) {
    if (!node["sample_time"].IsDefined()) {
      in.fail(node, path, "missing key 'sample_time' (needed to discretise Ac, Bc)");
    }
    m.continuous = true;
    m.Ac = A;
    m.Bc = B;
    discretise_zoh(m);
  } else {
    m.A = A;
    m.B = B;
  }
  const Index nu = m.B.cols();
  if (node["C"].IsDefined()) {
    m.C = in.matrix(node["C"], YamlReader::join(path, "C"), -1, n);
  } else {
    m.C = Matrix::Identity(n, n);
  }
  const Index ny = m.C.rows();
  if (node["D"].IsDefined()) {
    m.D = in.matrix(node["D"], YamlReader::join(path, "D"), ny, nu);
  } else {
    m.D = Matrix::Zero(ny, nu);
  }
  return m;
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

ConstraintSpec parse_constraints(const YamlReader& in, const YAML::Node& node,
                                 const std::string& path, Index nx, Index nu) {
  ConstraintSpec c;
  if (!node.IsDefined()) {
    parse_box(in, node, path, nx, c.x_min, c.x_max);
    parse_box(in, node, path, nu, c.u_min, c.u_max);
    return c;
  }
  in.expect_map(node, path, {"x", "u", "polytopes"});
  parse_box(in, node["x"], YamlReader::join(path, "x"), nx, c.x_min, c.x_max);
  parse_box(in, node["u"], YamlReader::join(path, "u"), nu, c.u_min, c.u_max);
  if (node["polytopes"].IsDefined()) {
    const YAML::Node list = node["polytopes"];
    const std::string lp = YamlReader::join(path, "polytopes");
    if (!list.IsSequence()) in.fail(list, lp, "expected a list of {over, H, h} maps");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string p = lp + "[" + std::to_string(i) + "]";
      const YAML::Node item = list[i];
      in.expect_map(item, p, {"over", "H", "h"});
      PolytopeSpec poly;
      Index dim = nx + nu;
      if (item["over"].IsDefined()) {
        const std::string over =
            in.choice(item["over"], YamlReader::join(p, "over"), {"x", "u", "xu"});
        poly.over = over == "x"   ? PolytopeSpec::Over::State
                    : over == "u" ? PolytopeSpec::Over::Input
                                  : PolytopeSpec::Over::StateInput;
        dim = over == "x" ? nx : over == "u" ? nu : nx + nu;
      }
      poly.H = in.matrix(in.required(item, p, "H"), YamlReader::join(p, "H"), -1, dim);
      poly.h = in.vector(in.required(item, p, "h"), YamlReader::join(p, "h"), poly.H.rows(), false,
                         true);
      c.polytopes.push_back(std::move(poly));
    }
  }
  return c;
}

OffsetCostSpec parse_offset_cost(const YamlReader& in, const YAML::Node& node,
                                 const std::string& path, Index nx, Index nu, Index ny) {
  OffsetCostSpec o;
  o.Qs = Matrix::Identity(ny, ny) * 100.0;
  o.Rs = Matrix::Identity(nu, nu);
  if (!node.IsDefined()) return o;
  in.expect_map(node, path, {"kind", "T", "T_scale", "Qs", "Rs", "alpha"});
  if (node["kind"].IsDefined()) {
    const std::string k =
        in.choice(node["kind"], YamlReader::join(path, "kind"),
                  {"state_quadratic", "output_quadratic", "one_norm", "inf_norm"});
    o.kind = k == "state_quadratic"    ? OffsetCostSpec::Kind::StateQuadratic
             : k == "output_quadratic" ? OffsetCostSpec::Kind::OutputQuadratic
             : k == "one_norm"         ? OffsetCostSpec::Kind::OneNorm
                                       : OffsetCostSpec::Kind::InfNorm;
  }
  if (node["T"].IsDefined()) {
    const std::string p = YamlReader::join(path, "T");
    o.T = in.weight(node["T"], p, nx);
    checked(in, node["T"], p, [&] { check_positive_definite(o.T, p); });
  }
  if (node["T_scale"].IsDefined()) {
    const std::string p = YamlReader::join(path, "T_scale");
    o.T_scale = in.number(node["T_scale"], p);
    if (!(o.T_scale > 0)) in.fail(node["T_scale"], p, "expected a positive number");
  }
  if (node["Qs"].IsDefined()) {
    const std::string p = YamlReader::join(path, "Qs");
    o.Qs = in.weight(node["Qs"], p, ny);
    checked(in, node["Qs"], p, [&] { check_positive_semidefinite(o.Qs, p); });
  }
  if (node["Rs"].IsDefined()) {
    const std::string p = YamlReader::join(path, "Rs");
    o.Rs = in.weight(node["Rs"], p, nu);
    checked(in, node["Rs"], p, [&] { check_positive_semidefinite(o.Rs, p); });
  }
  if (node["alpha"].IsDefined()) {
    const std::string p = YamlReader::join(path, "alpha");
    o.alpha = in.number(node["alpha"], p);
    if (!(o.alpha > 0)) in.fail(node["alpha"], p, "expected a positive number");
  }
  return o;
}

ControllerSpec parse_controller(const YamlReader& in, const YAML::Node& node,
                                const std::string& path, Index nx, Index nu, Index ny) {
  in.expect_map(node, path,
                {"kind", "N", "Q", "R", "terminal", "lambda", "offset_cost", "target", "solver"});
  ControllerSpec c;
  const std::string kind =
      in.choice(in.required(node, path, "kind"), YamlReader::join(path, "kind"),
                {"target", "tracking_mpc", "mpc_for_tracking"});
  c.kind = kind == "target"         ? ControllerKind::Target
           : kind == "tracking_mpc" ? ControllerKind::TrackingMpc
                                    : ControllerKind::MpcForTracking;
  if (node["N"].IsDefined()) {
    const std::string p = YamlReader::join(path, "N");
    c.N = in.integer(node["N"], p);
    if (c.N < 1) in.fail(node["N"], p, "expected a horizon N >= 1, got " + std::to_string(c.N));
  }
  c.Q = Matrix::Identity(nx, nx);
  c.R = Matrix::Identity(nu, nu);
  if (node["Q"].IsDefined()) {
    const std::string p = YamlReader::join(path, "Q");
    c.Q = in.weight(node["Q"], p, nx);
    checked(in, node["Q"], p, [&] { check_positive_semidefinite(c.Q, p); });
  }
  if (node["R"].IsDefined()) {
    const std::string p = YamlReader::join(path, "R");
    c.R = in.weight(node["R"], p, nu);
    checked(in, node["R"], p, [&] { check_positive_definite(c.R, p); });
  }
  if (node["terminal"].IsDefined()) {
    const std::string t = in.choice(node["terminal"], YamlReader::join(path, "terminal"),
                                    {"invariant_set", "equality"});
    c.terminal = t == "equality" ? TerminalKind::Equality : TerminalKind::InvariantSet;
  }
  if (node["lambda"].IsDefined()) {
    const std::string p = YamlReader::join(path, "lambda");
    c.lambda = in.number(node["lambda"], p);
    if (!(c.lambda > 0 && c.lambda < 1)) {
      in.fail(node["lambda"], p, "expected a number in (0, 1), got " + node["lambda"].Scalar());
    }
  }
  c.offset_cost =
      parse_offset_cost(in, node["offset_cost"], YamlReader::join(path, "offset_cost"), nx, nu, ny);
  c.target.Qs = Matrix::Identity(ny, ny) * 100.0;
  c.target.Rs = Matrix::Identity(nu, nu);
  if (node["target"].IsDefined()) {
    const std::string tp = YamlReader::join(path, "target");
    const YAML::Node t = node["target"];
    in.expect_map(t, tp, {"Qs", "Rs"});
    if (t["Qs"].IsDefined()) {
      const std::string p = YamlReader::join(tp, "Qs");
      c.target.Qs = in.weight(t["Qs"], p, ny);
      checked(in, t["Qs"], p, [&] { check_positive_semidefinite(c.target.Qs, p); });
    }
    if (t["Rs"].IsDefined()) {
      const std::string p = YamlReader::join(tp, "Rs");
      c.target.Rs = in.weight(t["Rs"], p, nu);
      checked(in, t["Rs"], p, [&] { check_positive_semidefinite(c.target.Rs, p); });
    }
  }
  if (node["solver"].IsDefined()) {
    const std::string sp = YamlReader::join(path, "solver");
    const YAML::Node s = node["solver"];
    in.expect_map(s, sp, {"kind", "max_iterations", "tolerance"});
    if (s["kind"].IsDefined()) c.solver.kind = in.text(s["kind"], YamlReader::join(sp, "kind"));
    if (s["max_iterations"].IsDefined()) {
      const std::string p = YamlReader::join(sp, "max_iterations");
      c.solver.max_iterations = in.integer(s["max_iterations"], p);
      if (c.solver.max_iterations < 1) in.fail(s["max_iterations"], p, "expected an integer >= 1");
    }
    if (s["tolerance"].IsDefined()) {
      const std::string p = YamlReader::join(sp, "tolerance");
      c.solver.tolerance = in.number(s["tolerance"], p);
      if (!(c.solver.tolerance > 0)) in.fail(s["tolerance"], p, "expected a positive number");
    }
  }
  return c;
}

EstimatorSpec parse_estimator(const YamlReader& in, const YAML::Node& node, const std::string& path,
                              const ModelSpec& model) {
  EstimatorSpec e;
  const Index nx = model.nx(), nu = model.nu(), ny = model.ny();
  if (!node.IsDefined()) return e;
  in.expect_map(node, path,
                {"kind", "disturbance", "Bd", "Cd", "Qx", "Qd", "Rv", "x0", "d0", "d_max"});
  const std::string kind = in.choice(in.required(node, path, "kind"),
                                     YamlReader::join(path, "kind"), {"none", "offset_free"});
  if (kind == "none") return e;
  e.enabled = true;
  const std::string dp = YamlReader::join(path, "disturbance");
  if (node["disturbance"].IsDefined()) {
    e.disturbance = in.choice(node["disturbance"], dp, {"input", "output", "custom"});
  } else {
    e.disturbance = node["Bd"].IsDefined() || node["Cd"].IsDefined() ? "custom" : "output";
  }
  if (e.disturbance == "input") {
    // Input disturbance: d enters like u (B_d = B, C_d = D); n_d = nu.
    e.Bd = model.B;
    e.Cd = model.D;
  } else if (e.disturbance == "output") {
    // Output disturbance (the MATLAB default): B_d = 0, C_d = I; n_d = ny.
    e.Bd = Matrix::Zero(nx, ny);
    e.Cd = Matrix::Identity(ny, ny);
  }
  if (e.disturbance != "custom" && (node["Bd"].IsDefined() || node["Cd"].IsDefined())) {
    in.fail(node[node["Bd"].IsDefined() ? "Bd" : "Cd"], dp,
            "Bd/Cd are given, so the disturbance model is 'custom', not '" + e.disturbance + "'");
  }
  if (e.disturbance == "custom") {
    const std::string bp = YamlReader::join(path, "Bd");
    const std::string cp = YamlReader::join(path, "Cd");
    if (node["Bd"].IsDefined()) {
      e.Bd = in.matrix(node["Bd"], bp, nx, -1);
      e.Cd = node["Cd"].IsDefined() ? in.matrix(node["Cd"], cp, ny, e.Bd.cols())
                                    : Matrix::Zero(ny, e.Bd.cols());
    } else if (node["Cd"].IsDefined()) {
      e.Cd = in.matrix(node["Cd"], cp, ny, -1);
      e.Bd = Matrix::Zero(nx, e.Cd.cols());
    } else {
      in.fail(node, path, "missing key 'Bd' or 'Cd' (disturbance: custom)");
    }
  }
  const Index nd = e.nd();
  e.Qx = Matrix::Identity(nx, nx) * 1e-4;
  e.Qd = Matrix::Identity(nd, nd) * 1e-2;
  e.Rv = Matrix::Identity(ny, ny) * 1e-3;
  auto covariance = [&](const char* key, Index n, Matrix& out, bool definite) {
    if (!node[key].IsDefined()) return;
    const std::string p = YamlReader::join(path, key);
    out = in.weight(node[key], p, n);
    checked(in, node[key], p, [&] {
      if (definite) {
        check_positive_definite(out, p);
      } else {
        check_positive_semidefinite(out, p);
      }
    });
  };
  covariance("Qx", nx, e.Qx, false);
  covariance("Qd", nd, e.Qd, true);
  covariance("Rv", ny, e.Rv, true);
  e.x0 = node["x0"].IsDefined() ? in.vector(node["x0"], YamlReader::join(path, "x0"), nx)
                                : Vector::Zero(nx);
  e.d0 = node["d0"].IsDefined() ? in.vector(node["d0"], YamlReader::join(path, "d0"), nd)
                                : Vector::Zero(nd);
  // Bound |d_i| <= d_max_i over which the MPC controllers' terminal set is computed (mpc layer:
  // the invariant set covers every constant estimate in that box). Required by the MPC
  // controllers when a disturbance model is used; no default, so no silent choice.
  if (node["d_max"].IsDefined()) {
    e.d_max = in.vector(node["d_max"], YamlReader::join(path, "d_max"), nd);
    for (Index i = 0; i < e.d_max.size(); ++i) {
      if (!(e.d_max[i] > 0.0)) {
        in.fail(node["d_max"], YamlReader::join(path, "d_max"), "expected positive bounds");
      }
    }
  }
  (void)nu;
  return e;
}

PlantSpec parse_plant(const YamlReader& in, const YAML::Node& node, const std::string& path,
                      const ModelSpec& model) {
  PlantSpec p;
  p.model = model;
  if (node.IsDefined()) {
    in.expect_map(node, path, {"model", "x0", "disturbance", "noise"});
    if (node["model"].IsDefined()) {
      const std::string mp = YamlReader::join(path, "model");
      p.own_model = true;
      p.model = parse_model(in, node["model"], mp);
      auto same = [&](Index a, Index b, const char* what) {
        if (a != b) {
          in.fail(node["model"], mp,
                  std::string("expected the plant to have the prediction model's ") + what + " (" +
                      std::to_string(b) + "), got " + std::to_string(a));
        }
      };
      same(p.model.nx(), model.nx(), "number of states");
      same(p.model.nu(), model.nu(), "number of inputs");
      same(p.model.ny(), model.ny(), "number of outputs");
      if (std::abs(p.model.sample_time - model.sample_time) > 1e-12 * model.sample_time) {
        in.fail(node["model"], mp, "expected the prediction model's sample_time");
      }
    }
  }
  const Index nx = model.nx(), nu = model.nu(), ny = model.ny();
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

ReferenceSpec parse_reference(const YamlReader& in, const YAML::Node& node, const std::string& path,
                              Index ny, const std::string& file) {
  in.expect_map(node, path,
                {"kind", "steps", "initial", "slope", "start", "offset", "amplitude", "period",
                 "phase", "file"});
  ReferenceSpec r;
  const std::string kind =
      in.choice(in.required(node, path, "kind"), YamlReader::join(path, "kind"),
                {"piecewise_constant", "ramp", "sine", "csv"});
  auto forbid_others = [&](std::initializer_list<const char*> mine) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (key == "kind") continue;
      bool ok = false;
      for (const char* m : mine) ok = ok || key == m;
      if (!ok) {
        in.fail(it->first, YamlReader::join(path, key), "not a key of a '" + kind + "' reference");
      }
    }
  };
  if (kind == "piecewise_constant") {
    r.kind = ReferenceSpec::Kind::PiecewiseConstant;
    forbid_others({"steps"});
    const std::string sp = YamlReader::join(path, "steps");
    const YAML::Node steps = in.required(node, path, "steps");
    if (!steps.IsSequence() || steps.size() == 0) {
      in.fail(steps, sp, "expected a non-empty list of {time, value} maps");
    }
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const std::string ip = sp + "[" + std::to_string(i) + "]";
      in.expect_map(steps[i], ip, {"time", "value"});
      const double t = in.number(in.required(steps[i], ip, "time"), YamlReader::join(ip, "time"));
      if (!r.times.empty() && !(t > r.times.back())) {
        in.fail(steps[i]["time"], YamlReader::join(ip, "time"),
                "expected times in increasing order");
      }
      r.times.push_back(t);
      r.values.push_back(
          in.vector(in.required(steps[i], ip, "value"), YamlReader::join(ip, "value"), ny));
    }
  } else if (kind == "ramp") {
    r.kind = ReferenceSpec::Kind::Ramp;
    forbid_others({"initial", "slope", "start"});
    r.initial =
        in.vector(in.required(node, path, "initial"), YamlReader::join(path, "initial"), ny);
    r.slope = in.vector(in.required(node, path, "slope"), YamlReader::join(path, "slope"), ny);
    if (node["start"].IsDefined())
      r.start = in.number(node["start"], YamlReader::join(path, "start"));
  } else if (kind == "sine") {
    r.kind = ReferenceSpec::Kind::Sine;
    forbid_others({"offset", "amplitude", "period", "phase"});
    r.offset = node["offset"].IsDefined()
                   ? in.vector(node["offset"], YamlReader::join(path, "offset"), ny)
                   : Vector::Zero(ny);
    r.amplitude =
        in.vector(in.required(node, path, "amplitude"), YamlReader::join(path, "amplitude"), ny);
    const std::string pp = YamlReader::join(path, "period");
    r.period = in.number(in.required(node, path, "period"), pp);
    if (!(r.period > 0)) in.fail(node["period"], pp, "expected a positive number");
    if (node["phase"].IsDefined())
      r.phase = in.number(node["phase"], YamlReader::join(path, "phase"));
  } else {
    r.kind = ReferenceSpec::Kind::Csv;
    forbid_others({"file"});
    const std::string fp = YamlReader::join(path, "file");
    const YAML::Node fnode = in.required(node, path, "file");
    std::filesystem::path csv = in.text(fnode, fp);
    if (csv.is_relative()) csv = std::filesystem::path(file).parent_path() / csv;
    r.csv_file = csv.lexically_normal().string();
    try {
      detail::read_reference_csv(r.csv_file, ny, r.times, r.values);
    } catch (const ParseError& e) {
      in.fail(fnode, fp, std::string("cannot use the reference file: ") + e.what());
    }
  }
  return r;
}

SetsSpec parse_sets(const YamlReader& in, const YAML::Node& node, const std::string& path, Index ny,
                    int N, const ReferenceSpec& reference) {
  SetsSpec s;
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
  if (s.references.empty() && reference.kind == ReferenceSpec::Kind::PiecewiseConstant) {
    for (const Vector& v : reference.values) {
      const bool seen = std::any_of(s.references.begin(), s.references.end(),
                                    [&](const Vector& w) { return w == v; });
      if (!seen) s.references.push_back(v);
    }
  }
  if (s.horizons.empty()) s.horizons.push_back(N);
  return s;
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

const char* to_string(TerminalKind kind) noexcept {
  switch (kind) {
    case TerminalKind::InvariantSet: return "invariant_set";
    case TerminalKind::Equality: return "equality";
  }
  return "unknown";
}

const char* to_string(OffsetCostSpec::Kind kind) noexcept {
  switch (kind) {
    case OffsetCostSpec::Kind::StateQuadratic: return "state_quadratic";
    case OffsetCostSpec::Kind::OutputQuadratic: return "output_quadratic";
    case OffsetCostSpec::Kind::OneNorm: return "one_norm";
    case OffsetCostSpec::Kind::InfNorm: return "inf_norm";
  }
  return "unknown";
}

const char* to_string(ReferenceSpec::Kind kind) noexcept {
  switch (kind) {
    case ReferenceSpec::Kind::PiecewiseConstant: return "piecewise_constant";
    case ReferenceSpec::Kind::Ramp: return "ramp";
    case ReferenceSpec::Kind::Sine: return "sine";
    case ReferenceSpec::Kind::Csv: return "csv";
  }
  return "unknown";
}

void reference_at(const ReferenceSpec& ref, double t, VectorRef r) noexcept {
  switch (ref.kind) {
    case ReferenceSpec::Kind::PiecewiseConstant:
    case ReferenceSpec::Kind::Csv: {
      std::size_t i = 0;
      // Small schedules: a linear scan; a long CSV: binary search over the sorted times.
      const auto it = std::upper_bound(ref.times.begin(), ref.times.end(), t);
      if (it != ref.times.begin()) i = static_cast<std::size_t>(it - ref.times.begin()) - 1;
      r = ref.values[i];
      break;
    }
    case ReferenceSpec::Kind::Ramp:
      r = ref.initial + ref.slope * std::max(0.0, t - ref.start);
      break;
    case ReferenceSpec::Kind::Sine:
      r = ref.offset + ref.amplitude * std::sin(2.0 * M_PI * t / ref.period + ref.phase);
      break;
  }
}

void ConstraintSpec::as_halfspaces(Matrix& H_z, Vector& h_z) const {
  const Index nx = x_min.size(), nu = u_min.size();
  Index rows = 0;
  for (Index i = 0; i < nx; ++i) rows += std::isfinite(x_min(i)) + std::isfinite(x_max(i));
  for (Index i = 0; i < nu; ++i) rows += std::isfinite(u_min(i)) + std::isfinite(u_max(i));
  for (const auto& p : polytopes) {
    for (Index i = 0; i < p.h.size(); ++i) rows += std::isfinite(p.h(i));
  }
  H_z = Matrix::Zero(rows, nx + nu);
  h_z.resize(rows);
  Index k = 0;
  auto add_box = [&](const Vector& lo, const Vector& hi, Index offset) {
    for (Index i = 0; i < lo.size(); ++i) {
      if (std::isfinite(hi(i))) {
        H_z(k, offset + i) = 1.0;
        h_z(k++) = hi(i);
      }
      if (std::isfinite(lo(i))) {
        H_z(k, offset + i) = -1.0;
        h_z(k++) = -lo(i);
      }
    }
  };
  add_box(x_min, x_max, 0);
  add_box(u_min, u_max, nx);
  for (const auto& p : polytopes) {
    for (Index i = 0; i < p.h.size(); ++i) {
      if (!std::isfinite(p.h(i))) continue;
      switch (p.over) {
        case PolytopeSpec::Over::State: H_z.row(k).head(nx) = p.H.row(i); break;
        case PolytopeSpec::Over::Input: H_z.row(k).tail(nu) = p.H.row(i); break;
        case PolytopeSpec::Over::StateInput: H_z.row(k) = p.H.row(i); break;
      }
      h_z(k++) = p.h(i);
    }
  }
}

double ConstraintSpec::violation(VectorCRef x, VectorCRef u) const {
  double v = 0.0;
  for (Index i = 0; i < x.size(); ++i) v = std::max({v, x(i) - x_max(i), x_min(i) - x(i)});
  for (Index i = 0; i < u.size(); ++i) v = std::max({v, u(i) - u_max(i), u_min(i) - u(i)});
  for (const auto& p : polytopes) {
    for (Index i = 0; i < p.h.size(); ++i) {
      double a = 0.0;
      switch (p.over) {
        case PolytopeSpec::Over::State: a = p.H.row(i).dot(x); break;
        case PolytopeSpec::Over::Input: a = p.H.row(i).dot(u); break;
        case PolytopeSpec::Over::StateInput:
          a = p.H.row(i).head(x.size()).dot(x) + p.H.row(i).tail(u.size()).dot(u);
          break;
      }
      v = std::max(v, a - p.h(i));
    }
  }
  return v;
}

Index Scenario::steps() const {
  return static_cast<Index>(std::llround(duration / model.sample_time));
}

SourceLocation Scenario::locate(const std::string& key_path) const {
  std::string p = key_path;
  while (true) {
    const auto it = locations.find(p);
    if (it != locations.end()) return it->second;
    const auto cut = p.find_last_of(".[");
    if (cut == std::string::npos) return {};
    p = p.substr(0, cut);
  }
}

void throw_at(const Scenario& scenario, const std::string& key_path, const std::string& what) {
  const SourceLocation loc = scenario.locate(key_path);
  throw ParseError(scenario.file, loc.line, loc.column, key_path + ": " + what);
}

Scenario parse_scenario(const std::string& text, const std::string& file) {
  Scenario s;
  s.file = file;
  YamlReader in(file, &s.locations);
  const YAML::Node root = in.parse(text);
  if (!root.IsDefined() || root.IsNull()) {
    throw ParseError(file, 1, 1, "empty file: expected a scenario (model, controller, ...)");
  }
  in.expect_map(root, "",
                {"name", "description", "model", "constraints", "controller", "estimator", "plant",
                 "reference", "duration", "sets"});
  s.name = root["name"].IsDefined() ? in.text(root["name"], "name")
                                    : std::filesystem::path(file).stem().string();
  if (root["description"].IsDefined()) s.description = in.text(root["description"], "description");
  s.model = parse_model(in, in.required(root, "", "model"), "model");
  const Index nx = s.model.nx(), nu = s.model.nu(), ny = s.model.ny();
  s.constraints = parse_constraints(in, root["constraints"], "constraints", nx, nu);
  s.controller =
      parse_controller(in, in.required(root, "", "controller"), "controller", nx, nu, ny);
  s.estimator = parse_estimator(in, root["estimator"], "estimator", s.model);
  s.plant = parse_plant(in, root["plant"], "plant", s.model);
  s.reference = parse_reference(in, in.required(root, "", "reference"), "reference", ny, file);
  const YAML::Node d = in.required(root, "", "duration");
  s.duration = in.number(d, "duration");
  if (!(s.duration > 0)) in.fail(d, "duration", "expected a positive duration in seconds");
  if (s.steps() < 1) {
    in.fail(d, "duration",
            "expected at least one sample period (sample_time " +
                std::to_string(s.model.sample_time) + " s)");
  }
  s.sets = parse_sets(in, root["sets"], "sets", ny, s.controller.N, s.reference);
  return s;
}

Scenario load_scenario(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ParseError(path.string(), 0, 0, "cannot open the file for reading");
  std::ostringstream os;
  os << f.rdbuf();
  return parse_scenario(os.str(), path.string());
}

}  // namespace trackmpc::io
