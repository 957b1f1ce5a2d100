// Campaign files: reading them (with located errors), sampling case i and writing it as a
// scenario text that the ordinary scenario parser reads.
#include "trackmpc/io/campaign.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "io/campaign_impl.hpp"
#include "io/yaml_reader.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/io/scenario.hpp"

namespace trackmpc::io {
namespace {

using detail::Distribution;
using detail::PathStep;
using detail::Range;
using detail::Variation;
using detail::YamlReader;

std::string read_file(const std::filesystem::path& path) {
  return detail::read_input_file(path);
}

// "plant.x0[0]", "reference.steps[1].value": keys separated by '.', each followed by any
// number of [index]. Returns false on a syntax error.
bool parse_path(const std::string& path, std::vector<PathStep>& steps) {
  std::size_t i = 0;
  while (i < path.size()) {
    std::size_t j = i;
    while (j < path.size() && path[j] != '.' && path[j] != '[') ++j;
    if (j == i) return false;
    steps.push_back({path.substr(i, j - i), -1});
    while (j < path.size() && path[j] == '[') {
      const std::size_t close = path.find(']', j);
      if (close == std::string::npos || close == j + 1) return false;
      const std::string digits = path.substr(j + 1, close - j - 1);
      if (digits.find_first_not_of("0123456789") != std::string::npos) return false;
      steps.push_back({"", std::stol(digits)});
      j = close + 1;
    }
    if (j == path.size()) break;
    if (path[j] != '.' || j + 1 == path.size()) return false;
    i = j + 1;
  }
  return !steps.empty();
}

Range range(const YamlReader& in, const YAML::Node& node, const std::string& path, bool integer,
            double min_allowed) {
  Range r;
  if (node.IsScalar()) {
    r.lo = r.hi = integer ? in.integer(node, path) : in.number(node, path);
  } else {
    const Vector v = in.vector(node, path, 2);
    r = {v(0), v(1)};
    if (integer && (v(0) != std::floor(v(0)) || v(1) != std::floor(v(1))))
      in.fail(node, path, "expected integers [min, max]");
  }
  if (r.lo > r.hi) in.fail(node, path, "expected [min, max] with min <= max");
  if (r.lo < min_allowed)
    in.fail(node, path, "expected values >= " + detail::number_text(min_allowed));
  return r;
}

Distribution parse_distribution(const YamlReader& in, const YAML::Node& node,
                                const std::string& path) {
  in.expect_map(node, path, {"uniform", "normal", "choice", "integer"});
  if (node.size() != 1)
    in.fail(node, path, "expected exactly one of uniform, normal, choice, integer");
  Distribution d;
  const std::string kind = node.begin()->first.Scalar();
  const YAML::Node v = node.begin()->second;
  const std::string p = YamlReader::join(path, kind);
  if (kind == "uniform" || kind == "integer") {
    in.expect_map(v, p, {"min", "max"});
    d.kind = kind == "uniform" ? Distribution::Kind::Uniform : Distribution::Kind::Integer;
    const YAML::Node lo = in.required(v, p, "min"), hi = in.required(v, p, "max");
    d.a = kind == "uniform" ? in.number(lo, p + ".min") : in.integer(lo, p + ".min");
    d.b = kind == "uniform" ? in.number(hi, p + ".max") : in.integer(hi, p + ".max");
    if (d.a > d.b) in.fail(v, p, "impossible distribution: min > max");
  } else if (kind == "normal") {
    in.expect_map(v, p, {"mean", "std"});
    d.kind = Distribution::Kind::Normal;
    d.a = in.number(in.required(v, p, "mean"), p + ".mean");
    const YAML::Node s = in.required(v, p, "std");
    d.b = in.number(s, p + ".std");
    if (d.b < 0) in.fail(s, p + ".std", "impossible distribution: std < 0");
  } else {
    in.expect_map(v, p, {"values"});
    d.kind = Distribution::Kind::Choice;
    const YAML::Node values = in.required(v, p, "values");
    if (!values.IsSequence() || values.size() == 0)
      in.fail(values, p + ".values", "impossible distribution: expected a non-empty list");
    for (const auto& e : values) d.values.push_back(YAML::Clone(e));
  }
  return d;
}

std::vector<Variation> parse_vary(const YamlReader& in, const YAML::Node& node) {
  std::vector<Variation> out;
  if (!node.IsDefined()) return out;
  if (!node.IsSequence()) in.fail(node, "vary", "expected a list of {path, distribution}");
  for (std::size_t k = 0; k < node.size(); ++k) {
    const YAML::Node e = node[k];
    const std::string p = "vary[" + std::to_string(k) + "]";
    in.expect_map(e, p, {"path", "distribution"});
    Variation v;
    const YAML::Node pn = in.required(e, p, "path");
    v.path = in.text(pn, p + ".path");
    if (!parse_path(v.path, v.steps))
      in.fail(pn, p + ".path", "expected a field path like plant.x0[0], got '" + v.path + "'");
    v.distribution = parse_distribution(in, in.required(e, p, "distribution"), p + ".distribution");
    v.mark = pn.Mark();
    out.push_back(std::move(v));
  }
  return out;
}

detail::RandomSystem parse_system(const YamlReader& in, const YAML::Node& node) {
  detail::RandomSystem s;
  if (!node.IsDefined()) return s;
  const std::string p = "random_system";
  in.expect_map(node, p,
                {"n", "m", "p", "spectral_radius", "x_bound", "u_bound", "polytopes", "x0", "steps",
                 "reference_scale", "hold", "final_hold", "converging"});
  s.enabled = true;
  auto get = [&](const char* key, Range& r, bool integer, double min_allowed) {
    if (node[key].IsDefined()) r = range(in, node[key], p + "." + key, integer, min_allowed);
  };
  get("n", s.n, true, 1);
  get("m", s.m, true, 1);
  get("p", s.p, true, 1);
  get("spectral_radius", s.spectral_radius, false, 0);
  get("x_bound", s.x_bound, false, 1e-9);
  get("u_bound", s.u_bound, false, 1e-9);
  get("polytopes", s.polytopes, true, 0);
  get("x0", s.x0, false, 0);
  get("steps", s.steps, true, 1);
  get("reference_scale", s.reference_scale, false, 0);
  if (s.n.hi > 12 || s.m.hi > 6) in.fail(node, p, "expected n <= 12 and m <= 6");
  for (const char* key : {"hold", "final_hold"}) {
    if (!node[key].IsDefined()) continue;
    const int v = in.integer(node[key], p + "." + key);
    if (v < 1) in.fail(node[key], p + "." + key, "expected an integer >= 1 (samples)");
    (std::string(key) == "hold" ? s.hold : s.final_hold) = v;
  }
  if (node["converging"].IsDefined()) {
    const std::string kp = p + ".converging";
    s.converging = in.number(node["converging"], kp);
    if (!(s.converging >= 0.0 && s.converging <= 1.0)) {
      in.fail(node["converging"], kp, "expected a probability in [0, 1]");
    }
  }
  return s;
}

void parse_checks(const YamlReader& in, const YAML::Node& node, detail::Checks& c) {
  if (!node.IsDefined()) return;
  const std::string p = "campaign.checks";
  in.expect_map(node, p, {"feasibility", "constraints", "lyapunov", "target", "offset", "kkt"});
  if (node["feasibility"].IsDefined())
    c.feasibility = in.boolean(node["feasibility"], p + ".feasibility");
  auto tol = [&](const char* key, double& out) {
    const YAML::Node v = node[key];
    if (!v.IsDefined()) return;
    bool flag = true;
    if (v.IsScalar() && YAML::convert<bool>::decode(v, flag) && !flag) {
      out = detail::kNaN;  // false: not checked
      return;
    }
    out = in.number(v, p + "." + key);
    if (!(out >= 0)) in.fail(v, p + "." + key, "expected a tolerance >= 0 or false");
  };
  tol("constraints", c.constraints);
  tol("lyapunov", c.lyapunov);
  tol("target", c.target);
  tol("offset", c.offset);
  tol("kkt", c.kkt);
}

detail::QpFamily parse_qp(const YamlReader& in, const YAML::Node& node) {
  detail::QpFamily q;
  if (!node.IsDefined()) return q;
  const std::string p = "qp";
  in.expect_map(node, p,
                {"n", "m", "horizon", "infeasible", "duplicated_rows", "zero_width", "redundant"});
  if (node["n"].IsDefined()) q.n = range(in, node["n"], p + ".n", true, 1);
  if (node["m"].IsDefined()) q.m = range(in, node["m"], p + ".m", true, 1);
  if (node["horizon"].IsDefined()) q.horizon = range(in, node["horizon"], p + ".horizon", true, 1);
  for (auto [key, out] : {std::pair<const char*, double*>{"infeasible", &q.infeasible},
                          {"duplicated_rows", &q.duplicated_rows},
                          {"zero_width", &q.zero_width},
                          {"redundant", &q.redundant}}) {
    if (!node[key].IsDefined()) continue;
    *out = in.number(node[key], p + "." + key);
    if (*out < 0 || *out > 1) in.fail(node[key], p + "." + key, "expected a probability in [0, 1]");
  }
  return q;
}

// The `campaign:` section.
void parse_header(const YamlReader& in, const YAML::Node& node, Campaign::Impl& c) {
  in.expect_map(node, "campaign", {"name", "description", "kind", "cases", "seed", "checks"});
  c.name = node["name"].IsDefined() ? in.output_name(node["name"], "campaign.name")
                                    : std::filesystem::path(c.file).stem().string();
  if (node["description"].IsDefined())
    c.description = in.text(node["description"], "campaign.description");
  if (node["kind"].IsDefined()) {
    c.kind = in.choice(node["kind"], "campaign.kind", {"closed_loop", "qp"}) == "qp"
                 ? CampaignKind::Qp
                 : CampaignKind::ClosedLoop;
  }
  const YAML::Node cases = in.required(node, "campaign", "cases");
  const int n = in.integer(cases, "campaign.cases");
  if (n < 1)
    in.fail(cases, "campaign.cases", "expected at least one case, got " + std::to_string(n));
  c.cases = n;
  if (node["seed"].IsDefined()) {
    const int s = in.integer(node["seed"], "campaign.seed");
    if (s < 0) in.fail(node["seed"], "campaign.seed", "expected an integer >= 0");
    c.seed = static_cast<std::uint64_t>(s);
  }
  parse_checks(in, node["checks"], c.checks);
}

// Walks `steps` from root to the parent of the last step. Returns false (and the
// deepest path that exists in `why`) when the path is not in the tree.
bool locate(YAML::Node root, const std::vector<PathStep>& steps, YAML::Node& parent,
            std::string& why) {
  YAML::Node node = root;
  std::string seen;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const PathStep& s = steps[k];
    const bool last = k + 1 == steps.size();
    if (s.index >= 0) {
      if (!node.IsSequence() || static_cast<std::size_t>(s.index) >= node.size()) {
        why = (seen.empty() ? "the scenario" : seen) +
              (node.IsSequence() ? " has " + std::to_string(node.size()) + " entries"
                                 : " is not a list");
        return false;
      }
      seen += "[" + std::to_string(s.index) + "]";
    } else {
      if (!node.IsMap()) {
        why = (seen.empty() ? "the scenario" : seen) + " is not a map";
        return false;
      }
      const YAML::Node& cnode = node;
      if (!cnode[s.key].IsDefined()) {
        why = "there is no key '" + s.key + "' in " + (seen.empty() ? "the scenario" : seen);
        return false;
      }
      seen += (seen.empty() ? "" : ".") + s.key;
    }
    if (last) {
      parent.reset(node);
      return true;
    }
    // reset(), not operator=: assigning a YAML::Node overwrites the node it refers to.
    const YAML::Node next = s.index >= 0 ? node[static_cast<std::size_t>(s.index)] : node[s.key];
    node.reset(next);
  }
  return false;
}

YAML::Node sample_scalar(const Distribution& d, detail::Rng& rng) {
  switch (d.kind) {
    case Distribution::Kind::Uniform: return YAML::Node(detail::number_text(rng.uniform(d.a, d.b)));
    case Distribution::Kind::Normal:
      return YAML::Node(detail::number_text(d.a + d.b * rng.normal()));
    case Distribution::Kind::Integer:
      return YAML::Node(
          std::to_string(rng.integer(static_cast<long>(d.a), static_cast<long>(d.b))));
    case Distribution::Kind::Choice:
      return YAML::Clone(d.values[static_cast<std::size_t>(
          rng.integer(0, static_cast<long>(d.values.size()) - 1))]);
  }
  return YAML::Node();
}

// Writes one sample at the variation's path; a list of numbers there gets one independent
// sample per entry (uniform, normal, integer).
void apply(const Variation& v, detail::Rng& rng, YAML::Node& root, const std::string& file) {
  YAML::Node parent;
  std::string why;
  if (!locate(root, v.steps, parent, why)) {
    throw ParseError(file, v.mark.line + 1, v.mark.column + 1,
                     "vary: unknown field path '" + v.path + "': " + why);
  }
  const PathStep& s = v.steps.back();
  YAML::Node target = s.index >= 0 ? parent[static_cast<std::size_t>(s.index)] : parent[s.key];
  if (v.distribution.kind != Distribution::Kind::Choice && target.IsSequence()) {
    for (std::size_t k = 0; k < target.size(); ++k) target[k] = sample_scalar(v.distribution, rng);
    return;
  }
  if (s.index >= 0) {
    parent[static_cast<std::size_t>(s.index)] = sample_scalar(v.distribution, rng);
  } else {
    parent[s.key] = sample_scalar(v.distribution, rng);
  }
}

// Flow style for lists of scalars (vectors, matrix rows) keeps case files short and readable.
void flow_vectors(YAML::Node node) {
  if (node.IsSequence()) {
    bool scalars = true;
    for (const auto& e : node) scalars = scalars && e.IsScalar();
    bool rows = !scalars && node.size() > 0;
    for (const auto& e : node) {
      bool inner = e.IsSequence();
      for (const auto& x : e) inner = inner && x.IsScalar();
      rows = rows && inner;
    }
    if (scalars || rows) node.SetStyle(YAML::EmitterStyle::Flow);
    if (scalars || rows) return;
  }
  if (node.IsMap() || node.IsSequence()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      flow_vectors(node.IsMap() ? YAML::Node(it->second) : YAML::Node(*it));
    }
  }
}

// A CSV reference's file as an absolute path, so that the case file can live anywhere.
void anchor_csv(YAML::Node root, const std::string& base_dir) {
  YAML::Node ref = root["reference"];
  if (!ref.IsMap() || !ref["file"].IsDefined() || !ref["file"].IsScalar()) return;
  const std::filesystem::path f(ref["file"].Scalar());
  if (f.is_relative())
    ref["file"] = (std::filesystem::path(base_dir) / f).lexically_normal().string();
}

}  // namespace

namespace detail {

std::string number_text(double v) {
  char buf[40];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace detail

YAML::Node Campaign::Impl::case_node(Index i, std::uint64_t case_seed) const {
  YAML::Node root = YAML::Clone(base);
  if (system.enabled) {
    detail::Rng rng(detail::splitmix64(case_seed));
    detail::apply_random_system(system, rng, root);
  }
  for (std::size_t k = 0; k < vary.size(); ++k) {
    detail::Rng rng(detail::splitmix64(case_seed + 1 + k));
    apply(vary[k], rng, root, file);
  }
  root["name"] = name + "_case_" + std::to_string(i);
  anchor_csv(root, base_dir);
  return root;
}

Campaign::Campaign(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Campaign::~Campaign() = default;
Campaign::Campaign(Campaign&&) noexcept = default;
Campaign& Campaign::operator=(Campaign&&) noexcept = default;

Campaign Campaign::load(const std::filesystem::path& path) {
  return parse(read_file(path), path.string());
}

namespace {

// Case 0's ParseError ("case 0 of FILE:L:C: controller.horizon: unknown key ...") names lines of
// the generated case text; this reports it at the key's own line in the campaign's `base:`
// (the deepest node of the key path that the base has), as base.<key>.
[[noreturn]] void fail_in_base(const YamlReader& in, const YAML::Node& base, const ParseError& e) {
  const std::string what = e.what();
  const std::string located =
      e.file() + ":" + std::to_string(e.line()) + ":" + std::to_string(e.column()) + ": ";
  const std::string rest =
      what.compare(0, located.size(), located) == 0 ? what.substr(located.size()) : what;
  const std::size_t colon = rest.find(": ");
  const std::string key = colon == std::string::npos ? "" : rest.substr(0, colon);
  std::vector<YAML::Node> chain{base};  // (YAML::Node assignment writes into the node)
  std::size_t start = 0;
  while (!key.empty() && start <= key.size()) {
    const std::size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
    const std::size_t bracket = part.find('[');
    const YAML::Node& at = chain.back();
    if (!at.IsMap() || !at[part.substr(0, bracket)].IsDefined()) break;
    chain.push_back(at[part.substr(0, bracket)]);
    if (bracket != std::string::npos) {
      const std::size_t i = std::stoul(part.substr(bracket + 1));
      if (!chain.back().IsSequence() || i >= chain.back().size()) break;
      chain.push_back(chain.back()[i]);
    }
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  const std::string detail = colon == std::string::npos ? rest : rest.substr(colon + 2);
  in.fail(chain.back(), key.empty() ? std::string("base") : "base." + key,
          detail + " (case 0: the base with its first draws)");
}

}  // namespace

Campaign Campaign::parse(const std::string& text, const std::string& file) {
  auto c = std::make_unique<Impl>();
  c->file = file;
  const std::filesystem::path dir = std::filesystem::absolute(file).parent_path();
  c->base_dir = dir.string();
  YamlReader in(file, nullptr);
  const YAML::Node root = in.parse(text);
  if (!root.IsDefined() || root.IsNull())
    throw ParseError(file, 1, 1, "empty file: expected a campaign (campaign, base, vary)");
  in.expect_map(root, "", {"campaign", "base", "base_file", "random_system", "vary", "qp"});
  parse_header(in, in.required(root, "", "campaign"), *c);
  c->system = parse_system(in, root["random_system"]);
  c->vary = parse_vary(in, root["vary"]);
  if (c->kind == CampaignKind::Qp) {
    for (const char* key : {"base", "base_file", "random_system", "vary"}) {
      if (root[key].IsDefined()) in.fail(root[key], key, "not used by a qp campaign");
    }
    c->qp = parse_qp(in, root["qp"]);
    c->metrics = detail::qp_metrics();
    return Campaign(std::move(c));
  }
  if (root["qp"].IsDefined()) in.fail(root["qp"], "qp", "used only by campaign.kind qp");
  if (root["base"].IsDefined() == root["base_file"].IsDefined())
    in.fail(root, "", "expected exactly one of 'base' (a scenario) and 'base_file' (its path)");
  YAML::Node base_at = root["base"].IsDefined() ? root["base"] : root["base_file"];
  if (root["base"].IsDefined()) {
    in.expect_map(root["base"], "base",
                  {"name", "description", "model", "constraints", "controller", "estimator",
                   "plant", "reference", "duration", "sets"});
    c->base = YAML::Clone(root["base"]);
  } else {
    std::filesystem::path p(in.text(root["base_file"], "base_file"));
    if (p.is_relative()) p = dir / p;
    YamlReader base_in(p.string(), nullptr);
    c->base = base_in.parse(read_file(p));
    c->base_dir = p.parent_path().string();
  }
  c->metrics = detail::closed_loop_metrics();
  // Case 0 must be a scenario: unknown field paths and a broken base are reported here, at the
  // campaign file's lines.
  Campaign out(std::move(c));
  const std::string text0 = out.case_text(0);
  try {
    (void)parse_scenario(text0, "case 0 of " + file);
  } catch (const ParseError& e) {
    if (root["base"].IsDefined()) fail_in_base(in, root["base"], e);
    in.fail(base_at, "base_file", std::string("case 0 is not a valid scenario: ") + e.what());
  }
  return out;
}

const std::string& Campaign::name() const {
  return impl_->name;
}
const std::string& Campaign::file() const {
  return impl_->file;
}
CampaignKind Campaign::kind() const {
  return impl_->kind;
}
Index Campaign::cases() const {
  return impl_->cases;
}
std::uint64_t Campaign::seed() const {
  return impl_->seed;
}
const std::vector<std::string>& Campaign::metric_names() const {
  return impl_->metrics;
}

bool Campaign::is_timing(const std::string& metric) {
  return metric.find("time_") != std::string::npos || metric.find("_us") != std::string::npos;
}

std::uint64_t Campaign::case_seed(Index i) const {
  return detail::splitmix64(detail::splitmix64(impl_->seed) + static_cast<std::uint64_t>(i));
}

std::string Campaign::case_text(Index i) const {
  if (i < 0 || i >= impl_->cases)
    throw InvalidArgument("index", "expected a case in [0, " + std::to_string(impl_->cases) +
                                       "), got " + std::to_string(i));
  if (impl_->kind == CampaignKind::Qp) return detail::qp_case_text(*impl_, i, case_seed(i));
  YAML::Node root = impl_->case_node(i, case_seed(i));
  flow_vectors(root);
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::Comment("case " + std::to_string(i) + " of campaign '" + impl_->name + "' (" +
                       impl_->file + ", seed " + std::to_string(impl_->seed) +
                       "): `trackmpc run` on this file replays it")
      << YAML::Newline << root;
  return std::string(out.c_str()) + "\n";
}

CaseResult Campaign::run_case(Index i) const {
  const std::string text = case_text(i);
  if (impl_->kind == CampaignKind::Qp) return detail::run_qp_case(*impl_, i, case_seed(i));
  return detail::run_closed_loop_case(*impl_, i, text);
}

}  // namespace trackmpc::io
