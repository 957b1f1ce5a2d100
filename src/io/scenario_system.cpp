// Scenario files, the system sections: the model (1), the constraint set Z (2), the estimator
// (10) and the simulated plant. See scenario_detail.hpp and docs/scenarios.md.
#include <cmath>
#include <string>
#include <vector>

#include "io/scenario_detail.hpp"
#include "trackmpc/core/check.hpp"

namespace trackmpc::io::detail {
namespace {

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

// estimator.disturbance as a map {outputs: [i, ...], inputs: [j, ...]} (1-based): one
// disturbance on each listed output (a column e_i of D_d, as output_disturbance), then one
// entering like each listed input (a column B[:, j] of B_d, as input_disturbance), in that order.
estimation::DisturbanceModel selected_disturbance(const YamlReader& in, const YAML::Node& node,
                                                  const std::string& path,
                                                  const model::LinearModel& model) {
  in.expect_map(node, path, {"outputs", "inputs"});
  std::vector<Index> outputs, inputs;
  if (node["outputs"].IsDefined()) {
    outputs = index_list(in, node["outputs"], YamlReader::join(path, "outputs"), model.p());
  }
  if (node["inputs"].IsDefined()) {
    inputs = index_list(in, node["inputs"], YamlReader::join(path, "inputs"), model.m());
  }
  if (outputs.empty() && inputs.empty()) in.fail(node, path, "missing key 'outputs' or 'inputs'");
  const Index no = Index(outputs.size()), nd = no + Index(inputs.size());
  estimation::DisturbanceModel d;
  d.Bd = Matrix::Zero(model.n(), nd);
  d.Dd = Matrix::Zero(model.p(), nd);
  for (Index k = 0; k < no; ++k) d.Dd(outputs[std::size_t(k)], k) = 1.0;
  for (Index k = no; k < nd; ++k) d.Bd.col(k) = model.B().col(inputs[std::size_t(k - no)]);
  return d;
}

}  // namespace

// The model block: A, B (or Ac, Bc with sample_time, discretised by the library's
// zero-order hold), C (default I), D (default 0), all validated by model::LinearModel.
ParsedModel parse_model(const YamlReader& in, const YAML::Node& node, const std::string& path,
                        const CstrPlantSpec* cstr) {
  in.expect_map(node, path, {"kind", "A", "B", "C", "D", "Ac", "Bc", "sample_time"});
  if (node["kind"].IsDefined() && in.choice(node["kind"], YamlReader::join(path, "kind"),
                                            {"linear", "linearised_plant"}) == "linearised_plant") {
    return linearised_model(in, node, path, cstr);
  }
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
  if (node["disturbance"].IsDefined() && node["disturbance"].IsMap()) {
    e.disturbance_kind = "selected";
  } else if (node["disturbance"].IsDefined()) {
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
  } else if (e.disturbance_kind == "selected") {
    e.disturbance = selected_disturbance(in, node["disturbance"], dp, model);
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
                      const model::LinearModel& model, const CstrPlantSpec* cstr) {
  PlantSpec p;
  if (node.IsDefined()) {
    in.expect_map(node, path, {"kind", "parameters", "model", "x0", "disturbance", "noise"});
    if (cstr != nullptr) {
      forbid_others(in, node, path, "a 'cstr' plant",
                    {"kind", "parameters", "x0", "disturbance", "noise"});
      p.cstr = *cstr;
    } else {
      forbid_others(in, node, path, "a 'linear' plant",
                    {"kind", "model", "x0", "disturbance", "noise"});
    }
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
    if (cstr != nullptr) {
      in.expect_map(d, dp, {"inlet_flow", "start"});  // inlet_flow: parse_cstr_plant
    } else {
      in.expect_map(d, dp, {"input", "state", "output", "start"});
    }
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
    if (cstr != nullptr) {
      in.expect_map(n, np, {"measurement", "seed"});  // sim::CstrPlant: measurement noise only
    } else {
      in.expect_map(n, np, {"process", "measurement", "seed"});
    }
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

}  // namespace trackmpc::io::detail
