#include "trackmpc/io/write.hpp"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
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

namespace {

namespace fs = std::filesystem;

// ".<name>.tmp-<pid>-<k>" or ".<name>.old-<pid>-<k>" beside the folder <name>: the pid, or -1
// when `entry` is not such a temporary of `name`.
long temporary_owner(const std::string& entry, const std::string& name) {
  for (const char* tag : {".tmp-", ".old-"}) {
    const std::string prefix = "." + name + tag;
    if (entry.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = entry.substr(prefix.size());
    const std::size_t dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos) return -1;
    long pid = 0;
    const auto res = std::from_chars(rest.data(), rest.data() + dash, pid);
    return res.ptr == rest.data() + dash ? pid : -1;
  }
  return -1;
}

// Removes the temporaries of `dir` whose process is gone (a run killed while writing).
void remove_stale_temporaries(const fs::path& parent, const std::string& name) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(parent, ec)) {
    const long pid = temporary_owner(e.path().filename().string(), name);
    if (pid <= 0 || pid == static_cast<long>(::getpid())) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // still running
    std::error_code ec2;
    fs::remove_all(e.path(), ec2);
  }
}

// An existing output folder may be replaced only when it holds nothing or an earlier result.
void check_replaceable(const fs::path& dir) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (!fs::exists(st)) return;
  if (!fs::is_directory(st)) {
    throw Error(dir.string() + ": cannot create the directory (Not a directory: a file is there)");
  }
  if (fs::is_empty(dir, ec) || fs::exists(dir / "summary.json", ec)) return;
  throw Error(dir.string() +
              ": exists and is not an earlier result (no summary.json); not replaced: choose "
              "another output folder or remove it");
}

// Puts the filled temporary folder in place of dir: one rename when dir does not exist, else
// an atomic exchange (renameat2 RENAME_EXCHANGE) and the removal of the earlier folder.
void replace_directory(const fs::path& tmp, const fs::path& dir, const fs::path& old) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(dir, ec))) {
    fs::rename(tmp, dir, ec);
    if (ec) throw Error(dir.string() + ": cannot create the directory (" + ec.message() + ")");
    return;
  }
  if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) == 0) {
    fs::remove_all(tmp, ec);  // tmp now holds the earlier run
    return;
  }
  // A file system without the exchange: two renames (a crash between them leaves the earlier
  // run under .<name>.old-*, removed by the next write; never a mix of the two runs).
  fs::rename(dir, old, ec);
  if (ec) throw Error(dir.string() + ": cannot replace the directory (" + ec.message() + ")");
  fs::rename(tmp, dir, ec);
  if (ec) {
    std::error_code ec2;
    fs::rename(old, dir, ec2);
    throw Error(dir.string() + ": cannot replace the directory (" + ec.message() + ")");
  }
  fs::remove_all(old, ec);
}

}  // namespace

void write_directory_atomic(const fs::path& dir, const std::function<void(const fs::path&)>& fill) {
  static std::atomic<unsigned> counter{0};
  const fs::path clean = dir.lexically_normal();
  const std::string name = (clean.has_filename() ? clean : clean.parent_path()).filename().string();
  if (name.empty() || name == "." || name == "..") {
    throw Error(dir.string() + ": expected an output folder below the current one, not '" +
                dir.string() + "' itself");
  }
  const fs::path target = clean.has_filename() ? clean : clean.parent_path();
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) {
    throw Error(target.string() + ": cannot create the directory (" + parent.string() + ": " +
                ec.message() + ")");
  }
  check_replaceable(target);
  remove_stale_temporaries(parent, name);
  const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const fs::path tmp = parent / ("." + name + ".tmp-" + tag);
  const fs::path old = parent / ("." + name + ".old-" + tag);
  if (!fs::create_directory(tmp, ec) || ec) {
    throw Error(target.string() + ": cannot create the directory (" +
                (ec ? ec.message() : std::string("a temporary is in the way")) + " in '" +
                parent.string() + "')");
  }
  try {
    fill(tmp);
    replace_directory(tmp, target, old);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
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
  header(out, "r", trace.r.cols());  // the controlled outputs (controller.outputs)
  header(out, "ra", trace.r_a.cols());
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

double constraint_violation(const mpc::Constraints& z, VectorCRef x, VectorCRef u) {
  double v = 0.0;
  for (Index i = 0; i < x.size(); ++i) v = std::max({v, x(i) - z.x_max(i), z.x_min(i) - x(i)});
  for (Index i = 0; i < u.size(); ++i) v = std::max({v, u(i) - z.u_max(i), z.u_min(i) - u(i)});
  for (Index i = 0; i < z.n_general(); ++i) {
    v = std::max(v, z.H_x.row(i).dot(x) + z.H_u.row(i).dot(u) - z.h(i));
  }
  return v;
}

TraceStatistics trace_statistics(const sim::Trace& trace, const mpc::Constraints& constraints,
                                 const std::vector<Index>& outputs) {
  TraceStatistics s;
  s.steps = trace.size();
  s.failed_steps = trace.failed_steps();
  if (constraints.x_min.size() != trace.nx() || constraints.u_min.size() != trace.nu()) {
    throw DimensionError("constraints",
                         "expected constraints for nx = " + std::to_string(trace.nx()) +
                             ", nu = " + std::to_string(trace.nu()));
  }
  for (Index k = 0; k < trace.size(); ++k) {
    s.max_constraint_violation = std::max(
        s.max_constraint_violation,
        constraint_violation(constraints, trace.x.row(k).transpose(), trace.u.row(k).transpose()));
  }
  if (trace.size() > 0) {
    const Index k = trace.size() - 1;
    s.final_tracking_errors = Vector::Zero(trace.r.cols());
    for (Index i = 0; i < trace.r.cols(); ++i) {
      const Index yi = outputs.empty() ? i : outputs[static_cast<std::size_t>(i)];
      s.final_tracking_errors(i) = std::abs(trace.y(k, yi) - trace.r(k, i));
    }
    s.final_tracking_error =
        s.final_tracking_errors.size() ? s.final_tracking_errors.maxCoeff() : 0;
  }
  s.solve_time_median_us = trace.solve_time_median_us();
  s.solve_time_max_us = trace.solve_time_max_us();
  return s;
}

namespace {

using nlohmann::json;

// An empty matrix (the library's default, not yet resolved by a set-up) is written as null.
json mat_or_default(const Matrix& M) {
  return M.size() == 0 ? json(nullptr) : detail::mat_json(M);
}

json model_json(const model::LinearModel& m, const std::optional<ContinuousModel>& c) {
  json j;
  j["A"] = detail::mat_json(m.A());
  j["B"] = detail::mat_json(m.B());
  j["C"] = detail::mat_json(m.C());
  j["D"] = detail::mat_json(m.D());
  j["sample_time"] = m.sample_time();
  j["continuous"] = c.has_value();
  if (c) {
    j["Ac"] = detail::mat_json(c->Ac);
    j["Bc"] = detail::mat_json(c->Bc);
  }
  return j;
}

json qp_json(const std::string& solver, const qp::QpSettings& q) {
  return {{"kind", solver}, {"max_iterations", q.max_iterations}, {"tolerance", q.tol_primal}};
}

json target_json(const mpc::TargetSettings& t) {
  return {{"Qs", mat_or_default(t.Q_s)}, {"Rs", mat_or_default(t.R_s)}};
}

// What the periodic and harmonic MPC settings share.
template <class Settings>
void periodic_json(const Settings& p, json& c) {
  c["N"] = p.horizon;
  c["period"] = p.period;
  c["Q"] = mat_or_default(p.Q);
  c["R"] = mat_or_default(p.R);
  c["S"] = mat_or_default(p.S);
  c["K"] = mat_or_default(p.K);
  c["lambda"] = p.lambda;
  c["shift_warm_start"] = p.shift_warm_start;
  c["regularisation"] = p.regularisation;
  c["tol_state"] = p.tol_state;
}

json controller_json(const Scenario& s) {
  json c;
  c["kind"] = to_string(s.controller_kind());
  if (const auto* t = std::get_if<mpc::TargetLqrSettings>(&s.controller)) {
    c["Q"] = mat_or_default(t->Q);
    c["R"] = mat_or_default(t->R);
    c["lambda"] = t->lambda;
    c["target"] = target_json(t->target);
    c["solver"] = qp_json(s.solver, t->target.qp);
  } else if (const auto* k = std::get_if<mpc::TrackingMpcSettings>(&s.controller)) {
    c["N"] = k->horizon;
    c["Q"] = mat_or_default(k->Q);
    c["R"] = mat_or_default(k->R);
    c["terminal"] = file_name(k->terminal);
    c["preview"] = k->preview;
    c["Q_preview"] = mat_or_default(k->Q_preview);
    c["lambda"] = k->lambda;
    c["target"] = target_json(k->target);
    c["solver"] = qp_json(s.solver, k->qp);
    c["solver"]["condensing"] = qp::to_string(k->condensing);
  } else if (const auto* p = std::get_if<mpc::PeriodicMpcSettings>(&s.controller)) {
    periodic_json(*p, c);
    c["solver"] = qp_json(s.solver, p->qp);
  } else if (const auto* h = std::get_if<mpc::HarmonicMpcSettings>(&s.controller)) {
    periodic_json(*h, c);
    c["facets"] = h->facets;
    c["solver"] = qp_json(s.solver, h->qp);
  } else {
    const auto& m = std::get<mpc::MpcForTrackingSettings>(s.controller);
    c["N"] = m.horizon;
    c["Q"] = mat_or_default(m.Q);
    c["R"] = mat_or_default(m.R);
    c["terminal"] = file_name(m.terminal);
    c["preview"] = m.preview;
    c["Q_preview"] = mat_or_default(m.Q_preview);
    c["lambda"] = m.lambda;
    json oc;
    oc["kind"] = file_name(m.offset);
    oc["T"] = mat_or_default(m.T);
    if (s.T_scale) oc["T_scale"] = *s.T_scale;
    oc["Qs"] = mat_or_default(m.Q_s);
    oc["Rs"] = mat_or_default(m.R_s);
    oc["alpha"] = m.alpha;
    c["offset_cost"] = oc;
    c["target"] = target_json(m.target);
    c["solver"] = qp_json(s.solver, m.qp);
    c["solver"]["condensing"] = qp::to_string(m.condensing);
    c["solver"]["coordinates"] = file_name(m.qp_coordinates);
  }
  return c;
}

json reference_json(const Scenario& s) {
  const mpc::Reference& r = s.reference;
  json ref;
  ref["kind"] = s.reference_kind();
  switch (r.kind()) {
    case mpc::Reference::Kind::Constant:
    case mpc::Reference::Kind::Piecewise:
      if (!s.reference_file.empty()) {
        ref["file"] = s.reference_file;
        ref["rows"] = r.times().size();
        break;
      }
      ref["steps"] = json::array();
      for (std::size_t i = 0; i < r.times().size(); ++i) {
        ref["steps"].push_back(
            {{"time", r.times()[i]}, {"value", detail::vec_json(r.values()[i])}});
      }
      break;
    case mpc::Reference::Kind::Ramp:
      ref["initial"] = detail::vec_json(r.initial());
      ref["slope"] = detail::vec_json(r.slope());
      ref["start"] = r.start();
      break;
    case mpc::Reference::Kind::Sine:
      ref["offset"] = detail::vec_json(r.offset());
      ref["amplitude"] = detail::vec_json(r.amplitude());
      ref["period"] = r.period();
      ref["phase"] = r.phase();
      break;
    case mpc::Reference::Kind::Sampled:
      ref["samples"] = detail::mat_json(r.samples());
      ref["dt"] = r.sample_time();
      if (!s.reference_file.empty()) ref["file"] = s.reference_file;  // a periodic CSV
      break;
  }
  return ref;
}

json scenario_object(const Scenario& s) {
  json j;
  j["name"] = s.name;
  j["description"] = s.description;
  j["file"] = s.file;
  j["model"] = model_json(s.model, s.continuous);
  const mpc::Constraints& z = s.constraints;
  json c;
  c["x"] = {{"min", detail::vec_json(z.x_min)}, {"max", detail::vec_json(z.x_max)}};
  c["u"] = {{"min", detail::vec_json(z.u_min)}, {"max", detail::vec_json(z.u_max)}};
  // The general rows H_x x + H_u u <= h, as one polytope over (x, u).
  c["polytopes"] = json::array();
  if (z.n_general() > 0) {
    Matrix H(z.n_general(), z.n() + z.m());
    H << z.H_x, z.H_u;
    c["polytopes"].push_back(
        {{"over", "xu"}, {"H", detail::mat_json(H)}, {"h", detail::vec_json(z.h)}});
  }
  j["constraints"] = c;
  j["controller"] = controller_json(s);
  if (!s.controlled_outputs.empty()) {
    json outputs = json::array();
    for (const Index i : s.controlled_outputs) outputs.push_back(i + 1);
    j["controller"]["outputs"] = outputs;  // 1-based, as in the file
  }
  j["model"]["kind"] = s.linearised_plant ? "linearised_plant" : "linear";
  const EstimatorConfig& e = s.estimator;
  if (e.enabled) {
    j["estimator"] = {{"kind", "offset_free"},
                      {"disturbance", e.disturbance_kind},
                      {"Bd", detail::mat_json(e.disturbance.Bd)},
                      {"Cd", detail::mat_json(e.disturbance.Dd)},
                      {"d_max", detail::vec_json(e.disturbance.d_max)},
                      {"Qx", mat_or_default(e.kalman.Qx)},
                      {"Qd", mat_or_default(e.kalman.Qd)},
                      {"Rv", mat_or_default(e.kalman.Rv)},
                      {"x0", detail::vec_json(e.x0)},
                      {"d0", detail::vec_json(e.d0)}};
  } else {
    j["estimator"] = {{"kind", "none"}};
  }
  const PlantSpec& p = s.plant;
  json plant;
  plant["kind"] = p.cstr ? "cstr" : "linear";
  if (p.cstr) {
    const sim::CstrParameters& c = p.cstr->parameters;
    plant["parameters"] = {{"F0", c.F0},
                           {"T0", c.T0},
                           {"c0", c.c0},
                           {"r", c.r},
                           {"k0", c.k0},
                           {"U", c.U},
                           {"E_over_R", c.E_over_R},
                           {"rho", c.rho},
                           {"Cp", c.Cp},
                           {"dH", c.dH}};
    plant["steady_state"] = {{"x", detail::vec_json(p.cstr->steady.x)},
                             {"u", detail::vec_json(p.cstr->steady.u)}};
    plant["inlet_flow_step"] = p.cstr->inlet_flow_step;
  }
  plant["own_model"] = p.model.has_value();
  if (p.model) plant["model"] = model_json(*p.model, p.continuous);
  plant["x0"] = detail::vec_json(p.x0);
  plant["disturbance"] = {{"input", detail::vec_json(p.input_disturbance)},
                          {"state", detail::vec_json(p.state_disturbance)},
                          {"output", detail::vec_json(p.output_disturbance)},
                          {"start", p.disturbance_start}};
  plant["noise"] = {{"process", detail::vec_json(p.process_noise)},
                    {"measurement", detail::vec_json(p.measurement_noise)},
                    {"seed", p.seed}};
  j["plant"] = plant;
  j["reference"] = reference_json(s);
  j["duration"] = s.duration;
  j["steps"] = s.steps();
  json sets;
  sets["references"] = json::array();
  for (const Vector& v : s.sets.references) sets["references"].push_back(detail::vec_json(v));
  sets["horizons"] = s.sets.horizons;
  j["sets"] = sets;
  return j;
}

}  // namespace

std::string scenario_json(const Scenario& scenario) {
  return scenario_object(scenario).dump(2);
}

nlohmann::json detail::statistics_json(const TraceStatistics& st) {
  return {{"steps", st.steps},
          {"failed_steps", st.failed_steps},
          {"max_constraint_violation", st.max_constraint_violation},
          {"final_tracking_error", st.final_tracking_error},
          {"final_tracking_errors", vec_json(st.final_tracking_errors)},
          {"solve_time_median_us", st.solve_time_median_us},
          {"solve_time_max_us", st.solve_time_max_us}};
}

void write_summary_json(const std::filesystem::path& path, const Scenario& scenario,
                        const TraceStatistics& st, const std::string& extra_json) {
  nlohmann::json j;
  j["kind"] = "closed_loop";
  j["name"] = scenario.name;
  j["scenario"] = scenario_object(scenario);
  j["dimensions"] = {{"nx", scenario.model.n()},
                     {"nu", scenario.model.m()},
                     {"ny", scenario.model.p()},
                     {"nd", scenario.estimator.enabled ? scenario.estimator.disturbance.nd() : 0}};
  j["statistics"] = detail::statistics_json(st);
  j["trace"] = "trace.csv";
  if (!extra_json.empty()) {
    const nlohmann::json extra = nlohmann::json::parse(extra_json, nullptr, false);
    if (!extra.is_object()) throw InvalidArgument("extra_json", "expected a JSON object");
    for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  }
  write_text_atomic(path, j.dump(2) + "\n");
}

}  // namespace trackmpc::io
