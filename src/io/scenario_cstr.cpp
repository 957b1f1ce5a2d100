// Scenario files, the nonlinear CSTR plant (plant.kind: cstr, sim::CstrPlant) and the
// prediction model linearised from it (model.kind: linearised_plant, sim::cstr_linearise).
// The parameters are sim::CstrParameters (their defaults are the library's); see
// docs/scenarios.md.
#include <string>

#include "io/scenario_detail.hpp"

namespace trackmpc::io::detail {

bool plant_is_cstr(const YamlReader& in, const YAML::Node& plant, const std::string& path) {
  if (!plant.IsDefined() || !plant.IsMap() || !plant["kind"].IsDefined()) return false;
  return in.choice(plant["kind"], YamlReader::join(path, "kind"), {"linear", "cstr"}) == "cstr";
}

CstrPlantSpec parse_cstr_plant(const YamlReader& in, const YAML::Node& node,
                               const std::string& path) {
  CstrPlantSpec c;
  sim::CstrParameters& p = c.parameters;
  const YAML::Node pn = node["parameters"];
  if (pn.IsDefined()) {
    const std::string pp = YamlReader::join(path, "parameters");
    in.expect_map(pn, pp, {"F0", "T0", "c0", "r", "k0", "E_over_R", "U", "rho", "Cp", "dH"});
    auto read = [&](const char* key, double& out, bool positive) {
      if (!pn[key].IsDefined()) return;
      out = positive ? positive_at(in, pn, pp, key) : in.number(pn[key], YamlReader::join(pp, key));
    };
    read("F0", p.F0, true);
    read("T0", p.T0, true);
    read("c0", p.c0, true);
    read("r", p.r, true);
    read("k0", p.k0, true);
    read("E_over_R", p.E_over_R, true);
    read("U", p.U, true);
    read("rho", p.rho, true);
    read("Cp", p.Cp, true);
    read("dH", p.dH, false);
  }
  checked(in, pn.IsDefined() ? pn : node, YamlReader::join(path, "parameters"),
          [&] { c.steady = sim::cstr_steady_state(p); });
  const YAML::Node d = node["disturbance"];
  if (d.IsDefined() && d["inlet_flow"].IsDefined()) {
    const std::string ip = YamlReader::join(YamlReader::join(path, "disturbance"), "inlet_flow");
    c.inlet_flow_step = in.number(d["inlet_flow"], ip);
    if (!(c.inlet_flow_step > -1.0)) {
      in.fail(d["inlet_flow"], ip,
              "expected a fraction of F0 greater than -1 (the inlet flow stays positive)");
    }
  }
  return c;
}

ParsedModel linearised_model(const YamlReader& in, const YAML::Node& node, const std::string& path,
                             const CstrPlantSpec* cstr) {
  forbid_others(in, node, path, "a 'linearised_plant' model", {"kind", "sample_time"});
  if (cstr == nullptr) {
    in.fail(node["kind"], YamlReader::join(path, "kind"),
            "a 'linearised_plant' model needs a nonlinear plant: expected plant.kind: cstr");
  }
  double sample_time = 1.0;
  if (node["sample_time"].IsDefined()) sample_time = positive_at(in, node, path, "sample_time");
  std::optional<model::LinearModel> m;
  checked(in, node, path,
          [&] { m = sim::cstr_linearise(cstr->parameters, cstr->steady, sample_time).model; });
  return ParsedModel{*m, std::nullopt};
}

}  // namespace trackmpc::io::detail
