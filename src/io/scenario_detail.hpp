#pragma once
// Private pieces of the scenario reader (src/io/scenario*.cpp): each section of a scenario file
// has its own file (scenario_system.cpp: model, constraints, estimator and plant;
// scenario_controller.cpp: the controller; scenario_reference.cpp: reference, sets and expect;
// scenario.cpp: the root map, the variants and the shared helpers below).
#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "io/yaml_reader.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io/scenario.hpp"

namespace trackmpc::io::detail {

constexpr double kInf = std::numeric_limits<double>::infinity();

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
               const char* key, Index n, Matrix& out);

// A positive number at map[key].
double positive_at(const YamlReader& in, const YAML::Node& map, const std::string& path,
                   const char* key);

// Rejects the keys of `node` (a map already checked by expect_map) that are not in `mine`:
// keys another kind uses are errors, not silently ignored.
void forbid_others(const YamlReader& in, const YAML::Node& node, const std::string& path,
                   const std::string& what, std::initializer_list<const char*> mine);

// An enum read by its file name: the names are file_name(value) for every value of `values`.
/// A non-empty list of distinct 1-based indices in [1, size], returned 0-based.
std::vector<Index> index_list(const YamlReader& in, const YAML::Node& node, const std::string& path,
                              Index size);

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

struct ParsedModel {
  model::LinearModel model;
  std::optional<ContinuousModel> continuous;
};

// ---- the sections, one function each (their files say what they read) ----

/// model: kind linear (A, B, ... or Ac, Bc) or linearised_plant (needs `cstr`, the plant's
/// spec; null when the plant is linear).
ParsedModel parse_model(const YamlReader& in, const YAML::Node& node, const std::string& path,
                        const CstrPlantSpec* cstr = nullptr);
/// True when plant.kind is cstr (the kind checked against linear, cstr).
bool plant_is_cstr(const YamlReader& in, const YAML::Node& plant, const std::string& path);
/// plant.parameters and plant.disturbance.inlet_flow of a cstr plant, its steady state.
CstrPlantSpec parse_cstr_plant(const YamlReader& in, const YAML::Node& node,
                               const std::string& path);
/// model.kind: linearised_plant (sim::cstr_linearise of `cstr`; fails when it is null).
ParsedModel linearised_model(const YamlReader& in, const YAML::Node& node, const std::string& path,
                             const CstrPlantSpec* cstr);
mpc::Constraints parse_constraints(const YamlReader& in, const YAML::Node& node,
                                   const std::string& path, Index nx, Index nu);
EstimatorConfig parse_estimator(const YamlReader& in, const YAML::Node& node,
                                const std::string& path, const model::LinearModel& model);
/// The plant; `cstr` is the already parsed spec of a cstr plant (null: linear).
PlantSpec parse_plant(const YamlReader& in, const YAML::Node& node, const std::string& path,
                      const model::LinearModel& model, const CstrPlantSpec* cstr = nullptr);
/// Fills sc.controller, sc.solver and sc.T_scale.
void parse_controller(const YamlReader& in, const YAML::Node& node, const std::string& path,
                      const Dims& d, Scenario& sc);
mpc::Reference parse_reference(const YamlReader& in, const YAML::Node& node,
                               const std::string& path, Index ny, double sample_time,
                               const std::string& file, std::string& csv_file);
SetsSpec parse_sets(const YamlReader& in, const YAML::Node& node, const std::string& path, Index ny,
                    int N, std::vector<Vector> default_references);
Expectations parse_expect(const YamlReader& in, const YAML::Node& node, const std::string& path);

}  // namespace trackmpc::io::detail
