#include "trackmpc/io/write.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>

#include "io/json_util.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::io {
namespace {

std::string errno_text(int err) {
  return std::strerror(err);
}

void append_number(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  char buf[32];
  // Shortest text that reads back as the same double.
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, res.ptr);
}

void header(std::string& out, const char* prefix, Index n) {
  for (Index i = 0; i < n; ++i) {
    out += ',';
    out += prefix;
    out += std::to_string(i + 1);
  }
}

void row(std::string& out, const RowMatrix& M, Index k) {
  for (Index i = 0; i < M.cols(); ++i) {
    out += ',';
    append_number(out, M(k, i));
  }
}

}  // namespace

void write_text_atomic(const std::filesystem::path& path, std::string_view text) {
  namespace fs = std::filesystem;
  static std::atomic<unsigned> counter{0};
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const fs::path tmp = dir / ("." + path.filename().string() + ".tmp-" +
                              std::to_string(::getpid()) + "-" + std::to_string(counter++));
  const std::string where = path.string();
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw Error(where + ": cannot write (" + errno_text(errno) + " in directory '" + dir.string() +
                "')");
  }
  auto fail = [&](const std::string& what, int err) {
    ::close(fd);
    std::error_code ec;
    fs::remove(tmp, ec);
    throw Error(where + ": " + what + " (" + errno_text(err) + ")");
  };
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write failed", errno);
    }
    done += static_cast<std::size_t>(n);
  }
  // The data must be on disk before the rename makes it visible under the final name.
  if (::fsync(fd) != 0) fail("fsync failed", errno);
  if (::close(fd) != 0) {
    const int err = errno;
    std::error_code ec;
    fs::remove(tmp, ec);
    throw Error(where + ": close failed (" + errno_text(err) + ")");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw Error(where + ": cannot replace the file (" + ec.message() + ")");
  }
}

std::string trace_csv(const sim::Trace& trace) {
  std::string out;
  out.reserve(static_cast<std::size_t>(trace.size() + 1) *
              static_cast<std::size_t>(16 * (2 + trace.nx() * 2 + trace.nu() + trace.ny() * 3)));
  out += "t";
  header(out, "x", trace.nx());
  header(out, "u", trace.nu());
  header(out, "y", trace.ny());
  header(out, "r", trace.ny());
  header(out, "ra", trace.ny());
  header(out, "xhat", trace.nx_hat());
  header(out, "dhat", trace.nd());
  out += ",status,cost,solve_time_us\n";
  for (Index k = 0; k < trace.size(); ++k) {
    append_number(out, trace.time(k));
    row(out, trace.x, k);
    row(out, trace.u, k);
    row(out, trace.y, k);
    row(out, trace.r, k);
    row(out, trace.r_a, k);
    row(out, trace.x_hat, k);
    row(out, trace.d_hat, k);
    out += ',';
    out += to_string(trace.status[static_cast<std::size_t>(k)]);
    out += ',';
    append_number(out, trace.cost(k));
    out += ',';
    append_number(out, trace.solve_time_us(k));
    out += '\n';
  }
  return out;
}

void write_trace_csv(const std::filesystem::path& path, const sim::Trace& trace) {
  write_text_atomic(path, trace_csv(trace));
}

TraceStatistics trace_statistics(const sim::Trace& trace, const ConstraintSpec& constraints) {
  TraceStatistics s;
  s.steps = trace.size();
  s.failed_steps = trace.failed_steps();
  if (constraints.x_min.size() != trace.nx() || constraints.u_min.size() != trace.nu()) {
    throw DimensionError("constraints",
                         "expected constraints for nx = " + std::to_string(trace.nx()) +
                             ", nu = " + std::to_string(trace.nu()));
  }
  for (Index k = 0; k < trace.size(); ++k) {
    s.max_constraint_violation =
        std::max(s.max_constraint_violation,
                 constraints.violation(trace.x.row(k).transpose(), trace.u.row(k).transpose()));
  }
  if (trace.size() > 0) {
    const Index k = trace.size() - 1;
    s.final_tracking_error = (trace.y.row(k) - trace.r.row(k)).cwiseAbs().maxCoeff();
  }
  s.solve_time_median_us = trace.solve_time_median_us();
  s.solve_time_max_us = trace.solve_time_max_us();
  return s;
}

namespace {

nlohmann::json model_json(const ModelSpec& m) {
  nlohmann::json j;
  j["A"] = detail::mat_json(m.A);
  j["B"] = detail::mat_json(m.B);
  j["C"] = detail::mat_json(m.C);
  j["D"] = detail::mat_json(m.D);
  j["sample_time"] = m.sample_time;
  j["continuous"] = m.continuous;
  if (m.continuous) {
    j["Ac"] = detail::mat_json(m.Ac);
    j["Bc"] = detail::mat_json(m.Bc);
  }
  return j;
}

nlohmann::json scenario_object(const Scenario& s) {
  nlohmann::json j;
  j["name"] = s.name;
  j["description"] = s.description;
  j["file"] = s.file;
  j["model"] = model_json(s.model);
  nlohmann::json c;
  c["x"] = {{"min", detail::vec_json(s.constraints.x_min)},
            {"max", detail::vec_json(s.constraints.x_max)}};
  c["u"] = {{"min", detail::vec_json(s.constraints.u_min)},
            {"max", detail::vec_json(s.constraints.u_max)}};
  c["polytopes"] = nlohmann::json::array();
  for (const auto& p : s.constraints.polytopes) {
    const char* over = p.over == PolytopeSpec::Over::State   ? "x"
                       : p.over == PolytopeSpec::Over::Input ? "u"
                                                             : "xu";
    c["polytopes"].push_back(
        {{"over", over}, {"H", detail::mat_json(p.H)}, {"h", detail::vec_json(p.h)}});
  }
  j["constraints"] = c;
  const ControllerSpec& k = s.controller;
  nlohmann::json ctrl;
  ctrl["kind"] = to_string(k.kind);
  ctrl["N"] = k.N;
  ctrl["Q"] = detail::mat_json(k.Q);
  ctrl["R"] = detail::mat_json(k.R);
  ctrl["terminal"] = to_string(k.terminal);
  ctrl["lambda"] = k.lambda;
  nlohmann::json oc;
  oc["kind"] = to_string(k.offset_cost.kind);
  if (k.offset_cost.T.size() > 0) {
    oc["T"] = detail::mat_json(k.offset_cost.T);
  } else {
    oc["T_scale"] = k.offset_cost.T_scale;
  }
  oc["Qs"] = detail::mat_json(k.offset_cost.Qs);
  oc["Rs"] = detail::mat_json(k.offset_cost.Rs);
  oc["alpha"] = k.offset_cost.alpha;
  ctrl["offset_cost"] = oc;
  ctrl["target"] = {{"Qs", detail::mat_json(k.target.Qs)}, {"Rs", detail::mat_json(k.target.Rs)}};
  ctrl["solver"] = {{"kind", k.solver.kind},
                    {"max_iterations", k.solver.max_iterations},
                    {"tolerance", k.solver.tolerance}};
  j["controller"] = ctrl;
  const EstimatorSpec& e = s.estimator;
  if (e.enabled) {
    j["estimator"] = {{"kind", "offset_free"},        {"disturbance", e.disturbance},
                      {"Bd", detail::mat_json(e.Bd)}, {"Cd", detail::mat_json(e.Cd)},
                      {"Qx", detail::mat_json(e.Qx)}, {"Qd", detail::mat_json(e.Qd)},
                      {"Rv", detail::mat_json(e.Rv)}, {"x0", detail::vec_json(e.x0)},
                      {"d0", detail::vec_json(e.d0)}};
  } else {
    j["estimator"] = {{"kind", "none"}};
  }
  const PlantSpec& p = s.plant;
  nlohmann::json plant;
  plant["own_model"] = p.own_model;
  if (p.own_model) plant["model"] = model_json(p.model);
  plant["x0"] = detail::vec_json(p.x0);
  plant["disturbance"] = {{"input", detail::vec_json(p.input_disturbance)},
                          {"state", detail::vec_json(p.state_disturbance)},
                          {"output", detail::vec_json(p.output_disturbance)},
                          {"start", p.disturbance_start}};
  plant["noise"] = {{"process", detail::vec_json(p.process_noise)},
                    {"measurement", detail::vec_json(p.measurement_noise)},
                    {"seed", p.seed}};
  j["plant"] = plant;
  const ReferenceSpec& r = s.reference;
  nlohmann::json ref;
  ref["kind"] = to_string(r.kind);
  switch (r.kind) {
    case ReferenceSpec::Kind::PiecewiseConstant: {
      ref["steps"] = nlohmann::json::array();
      for (std::size_t i = 0; i < r.times.size(); ++i) {
        ref["steps"].push_back({{"time", r.times[i]}, {"value", detail::vec_json(r.values[i])}});
      }
      break;
    }
    case ReferenceSpec::Kind::Csv:
      ref["file"] = r.csv_file;
      ref["rows"] = r.times.size();
      break;
    case ReferenceSpec::Kind::Ramp:
      ref["initial"] = detail::vec_json(r.initial);
      ref["slope"] = detail::vec_json(r.slope);
      ref["start"] = r.start;
      break;
    case ReferenceSpec::Kind::Sine:
      ref["offset"] = detail::vec_json(r.offset);
      ref["amplitude"] = detail::vec_json(r.amplitude);
      ref["period"] = r.period;
      ref["phase"] = r.phase;
      break;
  }
  j["reference"] = ref;
  j["duration"] = s.duration;
  j["steps"] = s.steps();
  nlohmann::json sets;
  sets["references"] = nlohmann::json::array();
  for (const Vector& v : s.sets.references) sets["references"].push_back(detail::vec_json(v));
  sets["horizons"] = s.sets.horizons;
  j["sets"] = sets;
  return j;
}

}  // namespace

std::string scenario_json(const Scenario& scenario) {
  return scenario_object(scenario).dump(2);
}

void write_summary_json(const std::filesystem::path& path, const Scenario& scenario,
                        const TraceStatistics& st, const std::string& extra_json) {
  nlohmann::json j;
  j["kind"] = "closed_loop";
  j["name"] = scenario.name;
  j["scenario"] = scenario_object(scenario);
  j["dimensions"] = {{"nx", scenario.model.nx()},
                     {"nu", scenario.model.nu()},
                     {"ny", scenario.model.ny()},
                     {"nd", scenario.estimator.enabled ? scenario.estimator.nd() : 0}};
  j["statistics"] = {{"steps", st.steps},
                     {"failed_steps", st.failed_steps},
                     {"max_constraint_violation", st.max_constraint_violation},
                     {"final_tracking_error", st.final_tracking_error},
                     {"solve_time_median_us", st.solve_time_median_us},
                     {"solve_time_max_us", st.solve_time_max_us}};
  j["trace"] = "trace.csv";
  if (!extra_json.empty()) {
    const nlohmann::json extra = nlohmann::json::parse(extra_json, nullptr, false);
    if (!extra.is_object()) throw InvalidArgument("extra_json", "expected a JSON object");
    for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  }
  write_text_atomic(path, j.dump(2) + "\n");
}

}  // namespace trackmpc::io
