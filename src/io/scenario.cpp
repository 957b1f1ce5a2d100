// Scenario files: YAML -> io::Scenario, i.e. straight into the library's settings structs.
// This file reads the root map and the variants; each section has its own file
// (scenario_detail.hpp). See docs/scenarios.md.
#include "trackmpc/io/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <variant>

#include "io/scenario_detail.hpp"
#include "io/yaml_reader.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::io {
namespace detail {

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

void forbid_others(const YamlReader& in, const YAML::Node& node, const std::string& path,
                   const std::string& what, std::initializer_list<const char*> mine) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    const YAML::Node key = it->first;
    const std::string k = key.Scalar();
    const bool ok = std::any_of(mine.begin(), mine.end(), [&](const char* m) { return k == m; });
    if (!ok) in.fail(key, YamlReader::join(path, k), "not a key of " + what);
  }
}

std::vector<Index> index_list(const YamlReader& in, const YAML::Node& node, const std::string& path,
                              Index size) {
  const std::string expected = "a non-empty list of distinct indices in 1.." + std::to_string(size);
  if (!node.IsSequence() || node.size() == 0) in.fail(node, path, "expected " + expected);
  std::vector<Index> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const int v = in.integer(node[i], path + "[" + std::to_string(i) + "]");
    const Index k = Index(v) - 1;
    if (v < 1 || Index(v) > size || std::find(out.begin(), out.end(), k) != out.end()) {
      in.fail(node[i], path, "expected " + expected + ", got " + std::to_string(v));
    }
    out.push_back(k);
  }
  return out;
}

}  // namespace detail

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

using namespace detail;

// The periodic and harmonic MPC's period T: controller.period, or (omitted) the number of
// samples of a periodic reference; both given, they must agree.
void resolve_period(const YamlReader& in, const YAML::Node& controller, Scenario& s) {
  Index* period = nullptr;
  if (auto* p = std::get_if<mpc::PeriodicMpcSettings>(&s.controller)) period = &p->period;
  if (auto* h = std::get_if<mpc::HarmonicMpcSettings>(&s.controller)) period = &h->period;
  if (period == nullptr) return;
  const bool periodic =
      s.reference.kind() == mpc::Reference::Kind::Sampled && s.reference.periodic();
  const Index samples = periodic ? s.reference.samples().cols() : 0;
  if (!controller["period"].IsDefined()) {
    if (!periodic) {
      in.fail(controller, "controller",
              "missing key 'period' (the period T in samples; or give a periodic reference)");
    }
    *period = samples;
  } else if (periodic && *period != samples) {
    in.fail(controller["period"], "controller.period",
            "expected the periodic reference's period, " + std::to_string(samples) +
                " samples, got " + std::to_string(*period));
  }
}

// One run's scenario from its root map: the file itself, or a variant completed with the file's
// sections (complete_with).
Scenario parse_root(const YamlReader& in, const YAML::Node& root, const std::string& file,
                    std::map<std::string, SourceLocation>& locations) {
  in.expect_map(root, "",
                {"name", "description", "model", "constraints", "controller", "estimator", "plant",
                 "reference", "duration", "sets", "expect", "variants"});
  locations[""] = {root.Mark().line + 1, root.Mark().column + 1};
  // A nonlinear plant first: a linearised_plant model is computed from it.
  std::optional<CstrPlantSpec> cstr;
  if (plant_is_cstr(in, root["plant"], "plant"))
    cstr = parse_cstr_plant(in, root["plant"], "plant");
  const YAML::Node mn = in.required(root, "", "model");
  ParsedModel pm = parse_model(in, mn, "model", cstr ? &*cstr : nullptr);
  Scenario s(std::move(pm.model));
  s.linearised_plant =
      mn.IsMap() && mn["kind"].IsDefined() && mn["kind"].Scalar() == "linearised_plant";
  s.continuous = std::move(pm.continuous);
  s.file = file;
  s.name = root["name"].IsDefined() ? in.output_name(root["name"], "name")
                                    : std::filesystem::path(file).stem().string();
  if (root["description"].IsDefined()) s.description = in.text(root["description"], "description");
  const Dims d{s.model.n(), s.model.m(), s.model.p()};
  s.constraints = parse_constraints(in, root["constraints"], "constraints", d.nx, d.nu);
  parse_controller(in, in.required(root, "", "controller"), "controller", d, s);
  s.estimator = parse_estimator(in, root["estimator"], "estimator", s.model);
  s.plant = parse_plant(in, root["plant"], "plant", s.model, cstr ? &*cstr : nullptr);
  s.reference = parse_reference(in, in.required(root, "", "reference"), "reference",
                                s.controlled_size(), s.model.sample_time(), file, s.reference_file);
  resolve_period(in, root["controller"], s);
  const YAML::Node dn = in.required(root, "", "duration");
  s.duration = in.number(dn, "duration");
  if (!(s.duration > 0)) in.fail(dn, "duration", "expected a positive duration in seconds");
  // The longest run a scenario may ask for (the replanning loop has the same bound): beyond it
  // the trace alone needs gigabytes, and a duration like 1e300 would overflow the step count.
  constexpr double kMaxScenarioSteps = 1e7;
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
      parse_sets(in, root["sets"], "sets", s.controlled_size(), static_cast<int>(s.horizon()),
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
