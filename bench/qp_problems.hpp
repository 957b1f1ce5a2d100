#pragma once
// The closed-loop MPC QPs of /work/shared/bench/qp/*.json (see that folder's README, section 1),
// built as OcpQps exactly as each file's "description" states. Header-only, used by
// bench_qp_closed_loop and by tests/qp (every closed loop is solved and checked there).
//
// Both formulations write J without ½; the OcpQp objective is ½[x;u]ᵀ[Q Sᵀ;S R][x;u] + ..., so
// every weight enters the OcpQp doubled (the minimiser is the same, multipliers are those of J).
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "trackmpc/qp/problem.hpp"

namespace trackmpc::bench {

struct ClosedLoopProblem {
  std::string name;
  std::string formulation;  // "mpc_for_tracking_terminal_equality" or "state_reference_tracking"
  Index n = 0, m = 0, N = 0;
  int steps = 0;
  Matrix A, B;
  Vector x_init;
  std::vector<Vector> reference;  // r(k) (output reference) or xr(k) (state reference)
  std::map<int, Vector> kicks;    // added to the plant state before the solve at step k
  qp::OcpQp ocp;                  // data of step 0; set_sample() changes x0 and the reference
  // Weights kept for the reference-dependent linear terms.
  Matrix Cy, T, Q, QN;
  Vector ws;  // workspace of set_sample (T r), sized by the loader

  bool tracking() const { return formulation == "mpc_for_tracking_terminal_equality"; }

  /// Per-sample data: x0 = x and the linear terms of reference(step). Real-time safe.
  void set_sample(const Vector& x, int step) {
    ocp.x0.head(n) = x;
    const Vector& r = reference[static_cast<std::size_t>(step)];
    if (tracking()) {
      // |C xs − r|²_T = xsᵀCᵀTC xs − 2 rᵀTC xs + const; xs sits after u(0) in stage 0's input.
      // Products into preallocated storage: a nested product would evaluate into a temporary.
      if (ws.size() != T.rows()) ws.resize(T.rows());  // sized once (by the loader)
      ws.noalias() = T * r;
      ocp.r[0].segment(m, n).noalias() = -2.0 * Cy.transpose() * ws;
    } else {
      for (Index k = 0; k < N; ++k) ocp.q[static_cast<std::size_t>(k)].noalias() = -2.0 * Q * r;
      ocp.q[static_cast<std::size_t>(N)].noalias() = -2.0 * QN * r;
    }
  }
  /// u*(0) from the stage-0 input of an OcpQp solution (the first m entries).
  Vector first_input(const Vector& u0) const { return u0.head(m); }
};

namespace detail {
inline Matrix json_matrix(const nlohmann::json& j) {
  const Index r = static_cast<Index>(j.size());
  const Index c = r ? static_cast<Index>(j[0].size()) : 0;
  Matrix M(r, c);
  for (Index i = 0; i < r; ++i)
    for (Index k = 0; k < c; ++k)
      M(i, k) = j[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)].get<double>();
  return M;
}
inline Vector json_vector(const nlohmann::json& j, double null_value = 0.0) {
  Vector v(static_cast<Index>(j.size()));
  for (Index i = 0; i < v.size(); ++i) {
    const auto& e = j[static_cast<std::size_t>(i)];
    v(i) = e.is_null() ? null_value : e.get<double>();
  }
  return v;
}
}  // namespace detail

/// Reads one problem file (throws std::runtime_error when it cannot be opened).
inline nlohmann::json read_problem_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  return nlohmann::json::parse(in);
}

/// Builds the OcpQp of one problem's data `j` (as read from `path`, named in errors); a caller
/// may change j["N"] first to pose the same model at another horizon (bench_qp_crossover).
inline ClosedLoopProblem build_closed_loop_problem(const nlohmann::json& j,
                                                   const std::string& path) {
  using detail::json_matrix;
  using detail::json_vector;
  ClosedLoopProblem p;
  p.name = j.at("name").get<std::string>();
  p.formulation = j.at("formulation").get<std::string>();
  p.n = j.at("n").get<Index>();
  p.m = j.at("m").get<Index>();
  p.N = j.at("N").get<Index>();
  p.steps = j.at("closed_loop_steps").get<int>();
  p.A = json_matrix(j.at("A"));
  p.B = json_matrix(j.at("B"));
  p.x_init = json_vector(j.at("x0"));
  for (const auto& r : j.at("reference")) p.reference.push_back(json_vector(r));
  for (const auto& [key, value] : j.at("kicks").items())
    p.kicks[std::stoi(key)] = json_vector(value);
  const Matrix Q = json_matrix(j.at("Q"));
  const Matrix R = json_matrix(j.at("R"));
  const Vector xmin = json_vector(j.at("xmin"), -qp::kInf),
               xmax = json_vector(j.at("xmax"), qp::kInf);
  const Vector umin = json_vector(j.at("umin"), -qp::kInf),
               umax = json_vector(j.at("umax"), qp::kInf);
  const Index n = p.n, m = p.m, N = p.N;
  p.Q = Q;
  if (p.tracking()) {
    // MPC for tracking with terminal equality (Limon et al. 2008; theory.md A.4): θ = (xs, us)
    // rides as extra inputs of stage 0 and extra states of stages 1..N.
    p.Cy = json_matrix(j.at("C"));
    p.T = json_matrix(j.at("T"));
    const double scale = j.at("steady_state_bound_scale").get<double>();
    const Index nt = n + m;
    std::vector<qp::StageDims> dims(static_cast<std::size_t>(N) + 1);
    dims[0] = {n, m + nt, n};  // g at stage 0: (A − I)xs + B us = 0
    for (Index k = 1; k < N; ++k) dims[static_cast<std::size_t>(k)] = {n + nt, m, 0};
    dims[static_cast<std::size_t>(N)] = {n + nt, 0, n};  // g at stage N: x(N) − xs = 0
    qp::OcpQp& o = p.ocp;
    o = qp::OcpQp(dims);
    const Matrix In = Matrix::Identity(n, n), It = Matrix::Identity(nt, nt);
    // Stage 0: state x(0); input (u(0), xs, us).
    o.A[0] = Matrix::Zero(n + nt, n);
    o.A[0].topRows(n) = p.A;
    o.B[0] = Matrix::Zero(n + nt, m + nt);
    o.B[0].topLeftCorner(n, m) = p.B;
    o.B[0].bottomRightCorner(nt, nt) = It;
    o.Q[0] = 2.0 * Q;  // |x(0) − xs|²_Q
    o.S[0].block(m, 0, n, n) = -2.0 * Q;
    o.R[0].block(m, m, n, n) = 2.0 * Q + 2.0 * p.Cy.transpose() * p.T * p.Cy;  // + |C xs − r|²_T
    o.R[0].block(0, 0, m, m) = 2.0 * R;                                        // |u(0) − us|²_R
    o.R[0].block(0, m + n, m, m) = -2.0 * R;
    o.R[0].block(m + n, 0, m, m) = -2.0 * R;
    o.R[0].block(m + n, m + n, m, m) = 2.0 * R;
    o.E[0].block(0, m, n, n) = p.A - In;  // xs = A xs + B us
    o.E[0].block(0, m + n, n, m) = p.B;
    o.g_lb[0].setZero();
    o.g_ub[0].setZero();
    o.u_lb[0].head(m) = umin;
    o.u_ub[0].head(m) = umax;
    o.u_lb[0].segment(m, n) = scale * xmin;
    o.u_ub[0].segment(m, n) = scale * xmax;
    o.u_lb[0].tail(m) = scale * umin;
    o.u_ub[0].tail(m) = scale * umax;
    for (Index k = 1; k <= N; ++k) {
      const auto s = static_cast<std::size_t>(k);
      if (k < N) {
        o.A[s] = Matrix::Identity(n + nt, n + nt);
        o.A[s].topLeftCorner(n, n) = p.A;
        o.B[s] = Matrix::Zero(n + nt, m);
        o.B[s].topRows(n) = p.B;
        // |x(k) − xs|²_Q on the state (x, xs, us) and |u(k) − us|²_R.
        o.Q[s].topLeftCorner(n, n) = 2.0 * Q;
        o.Q[s].block(0, n, n, n) = -2.0 * Q;
        o.Q[s].block(n, 0, n, n) = -2.0 * Q;
        o.Q[s].block(n, n, n, n) = 2.0 * Q;
        o.Q[s].block(2 * n, 2 * n, m, m) = 2.0 * R;
        o.R[s] = 2.0 * R;
        o.S[s].block(0, 2 * n, m, m) = -2.0 * R;
        o.u_lb[s] = umin;
        o.u_ub[s] = umax;
      }
      o.x_lb[s].head(n) = xmin;  // x(1..N); the θ copies are unbounded (bounded at stage 0)
      o.x_ub[s].head(n) = xmax;
    }
    o.D[static_cast<std::size_t>(N)].leftCols(n) = In;  // x(N) = xs
    o.D[static_cast<std::size_t>(N)].block(0, n, n, n) = -In;
    o.g_lb[static_cast<std::size_t>(N)].setZero();
    o.g_ub[static_cast<std::size_t>(N)].setZero();
  } else if (p.formulation == "state_reference_tracking") {
    p.QN = json_matrix(j.at("QN"));
    std::vector<qp::StageDims> dims(static_cast<std::size_t>(N) + 1, qp::StageDims{n, m, 0});
    dims[static_cast<std::size_t>(N)].nu = 0;
    qp::OcpQp& o = p.ocp;
    o = qp::OcpQp(dims);
    for (Index k = 0; k <= N; ++k) {
      const auto s = static_cast<std::size_t>(k);
      if (k < N) {
        o.A[s] = p.A;
        o.B[s] = p.B;
        o.Q[s] = 2.0 * Q;
        o.R[s] = 2.0 * R;
        o.u_lb[s] = umin;
        o.u_ub[s] = umax;
      } else {
        o.Q[s] = 2.0 * p.QN;
      }
      if (k >= 1) {
        o.x_lb[s] = xmin;
        o.x_ub[s] = xmax;
      }
    }
  } else {
    throw std::runtime_error(path + ": unknown formulation " + p.formulation);
  }
  p.set_sample(p.x_init, 0);
  return p;
}

/// Reads one problem file and builds its OcpQp (throws std::runtime_error on a bad file).
inline ClosedLoopProblem load_closed_loop_problem(const std::string& path) {
  return build_closed_loop_problem(read_problem_json(path), path);
}

/// Folder of the benchmark data: TRACKMPC_SHARED_DIR (defined by the build as
/// <source>/../shared), else the environment variable TRACKMPC_SHARED_DIR, else two levels up
/// (a git worktree under /work/wt/<name> sits one level deeper than /work/main).
inline std::string shared_dir() {
  auto exists = [](const std::string& d) { return std::ifstream(d + "/bench/README.md").good(); };
  std::vector<std::string> candidates;
#ifdef TRACKMPC_SHARED_DIR
  candidates.push_back(TRACKMPC_SHARED_DIR);
  {
    std::string s = TRACKMPC_SHARED_DIR;  // "<source>/../shared"
    const std::string tail = "/../shared";
    if (s.size() > tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0) {
      s.resize(s.size() - tail.size());  // <source>
      const auto slash = s.find_last_of('/');
      if (slash != std::string::npos) candidates.push_back(s.substr(0, slash) + "/../shared");
    }
  }
#endif
  if (const char* env = std::getenv("TRACKMPC_SHARED_DIR"))
    candidates.insert(candidates.begin() + (candidates.empty() ? 0 : 1), env);
  for (const auto& c : candidates) {
    if (exists(c)) return c;
  }
  throw std::runtime_error(
      "benchmark data not found (looked for bench/README.md under TRACKMPC_SHARED_DIR)");
}

/// Path of one problem file.
inline std::string closed_loop_problem_path(const std::string& name) {
  return shared_dir() + "/bench/qp/" + name + ".json";
}

/// The five problem files, in the README's order.
inline std::vector<std::string> closed_loop_problem_names() {
  return {"di_track",       "di_track_N10",    "di_track_N100", "quad_hover",
          "quad_hover_N30", "quad_hover_N100", "random_mpc"};
}

}  // namespace trackmpc::bench
