// Scenario files, the reference r(t), the sets section and the expect section. See
// scenario_detail.hpp and docs/scenarios.md.
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <vector>

#include "io/csv_reader.hpp"
#include "io/scenario_detail.hpp"

namespace trackmpc::io {
namespace detail {
namespace {

constexpr double kPi = 3.14159265358979323846;

// reference.file: the CSV "t, r_1, ..., r_ny" (relative to the scenario's folder) into times and
// values; `csv_file` gets its path. Its errors are reported at the key, with the CSV's own place.
void read_csv_at(const YamlReader& in, const YAML::Node& fnode, const std::string& fp,
                 const std::string& file, Index ny, std::string& csv_file,
                 std::vector<double>& times, std::vector<Vector>& values) {
  std::filesystem::path csv = in.text(fnode, fp);
  if (csv.is_relative()) csv = std::filesystem::path(file).parent_path() / csv;
  csv_file = csv.lexically_normal().string();
  try {
    detail::read_reference_csv(csv_file, ny, times, values);
  } catch (const ParseError& e) {
    in.fail(fnode, fp, std::string("cannot use the reference file: ") + e.what());
  }
}

// reference.shape: one period of T = reference.period samples, r(j), j = 0..T-1:
// square: high for j < T/2 (integer division), low after; sine: offset + amplitude sin(2πj/T +
// phase).
Matrix wave_samples(const YamlReader& in, const YAML::Node& node, const std::string& path,
                    Index ny) {
  const std::string shape =
      in.choice(node["shape"], YamlReader::join(path, "shape"), {"square", "sine"});
  forbid_others(in, node, path, "a '" + shape + "' periodic reference",
                shape == "square"
                    ? std::initializer_list<const char*>{"kind", "shape", "period", "high", "low"}
                    : std::initializer_list<const char*>{"kind", "shape", "period", "amplitude",
                                                         "offset", "phase"});
  const std::string pp = YamlReader::join(path, "period");
  const int T = in.integer(in.required(node, path, "period"), pp);
  if (T < 2) in.fail(node["period"], pp, "expected a period of at least 2 samples");
  auto vec = [&](const char* key) {
    return in.vector(in.required(node, path, key), YamlReader::join(path, key), ny, true);
  };
  Matrix r(ny, T);
  if (shape == "square") {
    const Vector high = vec("high"), low = vec("low");
    for (Index j = 0; j < T; ++j) r.col(j) = j < T / 2 ? high : low;
    return r;
  }
  const Vector amplitude = vec("amplitude");
  const Vector offset = node["offset"].IsDefined() ? vec("offset") : Vector(Vector::Zero(ny));
  const double phase =
      node["phase"].IsDefined() ? in.number(node["phase"], YamlReader::join(path, "phase")) : 0.0;
  for (Index j = 0; j < T; ++j) {
    for (Index i = 0; i < ny; ++i) {
      r(i, j) = offset(i) + amplitude(i) * std::sin(2.0 * kPi * double(j) / double(T) + phase);
    }
  }
  return r;
}

// kind periodic: one period of samples r(0..T-1), repeated (mpc::Reference::sampled, periodic,
// every sample_time): `samples` (p x T, a flat list when p = 1), `shape` (wave_samples) or
// `file` (a CSV at t = 0, T_s, 2 T_s, ...).
mpc::Reference periodic_reference(const YamlReader& in, const YAML::Node& node,
                                  const std::string& path, Index ny, double sample_time,
                                  const std::string& file, std::string& csv_file) {
  const int given = int(node["samples"].IsDefined()) + int(node["shape"].IsDefined()) +
                    int(node["file"].IsDefined());
  if (given != 1) {
    in.fail(node, path,
            "a 'periodic' reference needs exactly one of samples, shape (square or sine) or file");
  }
  Matrix samples;
  YAML::Node at = node;
  if (node["samples"].IsDefined()) {
    forbid_others(in, node, path, "a 'periodic' reference given by samples", {"kind", "samples"});
    at = node["samples"];
    samples = in.matrix(at, YamlReader::join(path, "samples"), ny, -1);
  } else if (node["shape"].IsDefined()) {
    samples = wave_samples(in, node, path, ny);
  } else {
    forbid_others(in, node, path, "a 'periodic' reference read from a file", {"kind", "file"});
    at = node["file"];
    const std::string fp = YamlReader::join(path, "file");
    std::vector<double> times;
    std::vector<Vector> values;
    read_csv_at(in, at, fp, file, ny, csv_file, times, values);
    samples.resize(ny, Index(values.size()));
    for (std::size_t j = 0; j < values.size(); ++j) {
      if (std::abs(times[j] - double(j) * sample_time) > 1e-9 * (1.0 + std::abs(times[j]))) {
        in.fail(at, fp,
                "expected one period sampled at t = j * sample_time, j = 0, 1, ...; row " +
                    std::to_string(j + 1) + " is at t = " + std::to_string(times[j]));
      }
      samples.col(Index(j)) = values[j];
    }
  }
  if (samples.cols() < 2) in.fail(at, path, "expected a period of at least 2 samples");
  mpc::Reference r;
  checked(in, at, path, [&] { r = mpc::Reference::sampled(samples, sample_time, 0.0, true); });
  return r;
}

}  // namespace

// r(t) as an mpc::Reference (validated by its factories); `csv_file` gets the CSV's path.
mpc::Reference parse_reference(const YamlReader& in, const YAML::Node& node,
                               const std::string& path, Index ny, double sample_time,
                               const std::string& file, std::string& csv_file) {
  in.expect_map(node, path,
                {"kind", "steps", "initial", "slope", "start", "offset", "amplitude", "period",
                 "phase", "file", "samples", "shape", "high", "low"});
  mpc::Reference r;
  std::vector<double> times;
  std::vector<Vector> values;
  const std::string kind =
      in.choice(in.required(node, path, "kind"), YamlReader::join(path, "kind"),
                {"piecewise_constant", "ramp", "sine", "csv", "periodic"});
  const std::string what = "a '" + kind + "' reference";
  if (kind == "periodic")
    return periodic_reference(in, node, path, ny, sample_time, file, csv_file);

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
    const YAML::Node fnode = in.required(node, path, "file");
    const std::string fp = YamlReader::join(path, "file");
    read_csv_at(in, fnode, fp, file, ny, csv_file, times, values);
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

}  // namespace detail

const char* Scenario::reference_kind() const noexcept {
  switch (reference.kind()) {
    case mpc::Reference::Kind::Constant:
    case mpc::Reference::Kind::Piecewise:
      return reference_file.empty() ? "piecewise_constant" : "csv";
    case mpc::Reference::Kind::Ramp: return "ramp";
    case mpc::Reference::Kind::Sine: return "sine";
    case mpc::Reference::Kind::Sampled: return reference.periodic() ? "periodic" : "sampled";
  }
  return "sampled";
}

}  // namespace trackmpc::io
