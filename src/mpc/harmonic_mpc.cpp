#include "trackmpc/mpc/harmonic_mpc.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "mpc/affine_qp.hpp"
#include "mpc/common.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/progress.hpp"
#include "trackmpc/core/timer.hpp"

namespace trackmpc::mpc {

using detail::Affine;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

struct HarmonicMpcForTracking::Impl {
  Impl(const model::LinearModel& mdl, const Constraints& z, const HarmonicMpcSettings& s,
       const estimation::DisturbanceModel& d)
      : model(mdl), Z(z), settings(s), dist(d) {
    const ProgressStage stage("harmonic MPC for tracking (N = " + std::to_string(s.horizon) + ")");
    check_settings();
    build_layout();
    build_trajectories();
    build_constraints();
    build_cost();
    if (settings.eliminate_equalities) eliminate_equalities();
    problem.setup(settings.qp);  // (scaling its objective did not pay: measured, bench_periodic)
    guess.resize(problem.dense);
    allocate_workspaces();
  }

  void check_settings() {
    n = model.n();
    m = model.m();
    p = model.p();
    nd = dist.nd();
    detail::check_artificial_settings(model, Z, settings, dist, 3);
    const Index T = settings.period;
    if (settings.facets == 0) settings.facets = T * ((16 + T - 1) / T);
    if (settings.facets < 3 || settings.facets % T != 0) {
      throw InvalidArgument("settings.facets",
                            "expected a multiple of the period T = " + std::to_string(T) +
                                " (>= 3), so that the shift by one sample maps the polygon onto "
                                "itself; got " +
                                std::to_string(settings.facets));
    }
    Zl = Z.scaled(settings.lambda);
    Zl.stacked(Hz, hz);
  }

  // Offsets of z = (u(0..N−1), x_e, x_sin, x_cos, u_e, u_sin, u_cos), of p = (x, r, d̂) and of
  // the row blocks.
  void build_layout() {
    N = settings.horizon;
    T = settings.period;
    M = settings.facets;
    q = Z.n_general();
    nr = Hz.rows();
    omega = 2.0 * kPi / static_cast<double>(T);
    nz = N * m + 3 * (n + m);
    np = n + p * T + nd;
    nc = (N - 1) * n + N * q + M * nr;
  }
  Index iu(Index j) const { return j * m; }
  Index ix(Index part) const { return N * m + part * n; }           // part 0 = e, 1 = sin, 2 = cos
  Index iuh(Index part) const { return N * m + 3 * n + part * m; }  // the same for u
  Index ir(Index j) const { return n + j * p; }
  Index id() const { return n + p * T; }
  Index px_row(Index j) const { return (j - 1) * n; }
  Index pg_row(Index j) const { return (N - 1) * n + j * q; }
  Index h_row(Index l, Index k) const { return (N - 1) * n + N * q + l * M + k; }

  // x(j) by the (corrected) dynamics, and x_h(j), u_h(j) as maps of z (they do not depend on
  // p: d̂ enters the harmonic through (H1) only).
  void build_trajectories() {
    X.assign(static_cast<std::size_t>(N + 1), Affine{Matrix::Zero(n, nz), Matrix::Zero(n, np)});
    X[0].P.leftCols(n).setIdentity();
    for (Index j = 0; j < N; ++j) {
      const Affine& from = X[static_cast<std::size_t>(j)];
      Affine& to = X[static_cast<std::size_t>(j + 1)];
      to.Z.noalias() = model.A() * from.Z;
      to.Z.middleCols(iu(j), m) += model.B();
      to.P.noalias() = model.A() * from.P;
      if (nd > 0) to.P.middleCols(id(), nd) += dist.Bd;
    }
  }
  // x_h(j) = x_e + x_sin sin(ωj) + x_cos cos(ωj) (rows n) and u_h(j) (rows m), over z.
  Matrix harmonic_x(Index j) const {
    Matrix E = Matrix::Zero(n, nz);
    const double t = omega * static_cast<double>(j);
    E.middleCols(ix(0), n).setIdentity();
    E.middleCols(ix(1), n) = std::sin(t) * Matrix::Identity(n, n);
    E.middleCols(ix(2), n) = std::cos(t) * Matrix::Identity(n, n);
    return E;
  }
  Matrix harmonic_u(Index j) const {
    Matrix E = Matrix::Zero(m, nz);
    const double t = omega * static_cast<double>(j);
    E.middleCols(iuh(0), m).setIdentity();
    E.middleCols(iuh(1), m) = std::sin(t) * Matrix::Identity(m, m);
    E.middleCols(iuh(2), m) = std::cos(t) * Matrix::Identity(m, m);
    return E;
  }

  // (H1) and x(N) = x_h(N) as 4n equalities.
  void harmonic_equalities() {
    const Matrix& A = model.A();
    const Matrix& B = model.B();
    const Matrix I = Matrix::Identity(n, n);
    const double c = std::cos(omega), s = std::sin(omega);
    Matrix E = Matrix::Zero(n, nz), Ep = Matrix::Zero(n, np);
    E.middleCols(ix(0), n) = A - I;  // (A − I) x_e + B u_e + B_d d̂ = 0
    E.middleCols(iuh(0), m) = B;
    if (nd > 0) Ep.middleCols(id(), nd) = dist.Bd;
    problem.set_equalities(0, E, Ep);
    E.setZero();
    Ep.setZero();
    E.middleCols(ix(1), n) = c * I - A;  // x_sin cos ω − x_cos sin ω − A x_sin − B u_sin = 0
    E.middleCols(ix(2), n) = -s * I;
    E.middleCols(iuh(1), m) = -B;
    problem.set_equalities(n, E, Ep);
    E.setZero();
    E.middleCols(ix(1), n) = s * I;  // x_sin sin ω + x_cos cos ω − A x_cos − B u_cos = 0
    E.middleCols(ix(2), n) = c * I - A;
    E.middleCols(iuh(2), m) = -B;
    problem.set_equalities(2 * n, E, Ep);
    problem.set_equalities(3 * n, X[static_cast<std::size_t>(N)].Z - harmonic_x(N),
                           X[static_cast<std::size_t>(N)].P);
  }

  // Z on the predictions (as the periodic MPC), (H2) for every row of λZ, the input bounds.
  void build_constraints() {
    problem.allocate(nz, np, 4 * n, nc);
    const Vector no_lb = Vector::Constant(q, -qp::kInf);
    for (Index j = 1; j < N; ++j) {
      const Affine& xj = X[static_cast<std::size_t>(j)];
      problem.set_rows(px_row(j), xj.Z, xj.P, Z.x_min, Z.x_max);
    }
    for (Index j = 0; j < N && q > 0; ++j) {
      const Affine& xj = X[static_cast<std::size_t>(j)];
      Matrix Mz = Z.H_x * xj.Z;
      Mz.middleCols(iu(j), m) += Z.H_u;
      problem.set_rows(pg_row(j), Mz, Z.H_x * xj.P, no_lb, Z.h);
    }
    const double ci = std::cos(kPi / static_cast<double>(M));
    const Matrix zero_p = Matrix::Zero(1, np);
    const Vector lo = Vector::Constant(1, -qp::kInf);
    for (Index l = 0; l < nr; ++l) {
      const auto ax = Hz.row(l).head(n);
      const auto au = Hz.row(l).tail(m);
      for (Index k = 0; k < M; ++k) {
        const double th = 2.0 * kPi * static_cast<double>(k) / static_cast<double>(M);
        const double w[3] = {ci, std::cos(th), std::sin(th)};
        Matrix row = Matrix::Zero(1, nz);
        for (Index part = 0; part < 3; ++part) {
          row.middleCols(ix(part), n) = w[part] * ax;
          row.middleCols(iuh(part), m) = w[part] * au;
        }
        problem.set_rows(h_row(l, k), row, zero_p, lo, Vector::Constant(1, ci * hz(l)));
      }
    }
    harmonic_equalities();
    for (Index j = 0; j < N; ++j) {
      problem.z_lb.segment(iu(j), m) = Z.u_min;
      problem.z_ub.segment(iu(j), m) = Z.u_max;
    }
  }

  // Stage cost about the harmonic and V_h over the window (the periodic MPC's V_p restricted to
  // harmonics), then the conditioning of H.
  void build_cost() {
    for (Index j = 0; j < N; ++j) {
      const Affine& xj = X[static_cast<std::size_t>(j)];
      problem.add_cost(xj.Z - harmonic_x(j), xj.P, settings.Q);
      Matrix Eu = -harmonic_u(j);
      Eu.middleCols(iu(j), m) += Matrix::Identity(m, m);
      problem.add_cost(Eu, Matrix::Zero(m, np), settings.R);
    }
    for (Index j = 0; j < T; ++j) {
      const Matrix Yz = model.C() * harmonic_x(j) + model.D() * harmonic_u(j);
      Matrix Yp = Matrix::Zero(p, np);
      Yp.middleCols(ir(j), p) = -Matrix::Identity(p, p);
      if (nd > 0) Yp.middleCols(id(), nd) = dist.Dd;
      problem.add_cost(Yz, Yp, settings.S);
    }
    // The polygon rows make the dual active set sensitive to an ill-conditioned H: flat
    // directions are regularised on H's null space only, with weight 1e-7·λ_max(H).
    reg = problem.condition(settings.regularisation, 1e-7);
  }

  // (H1) and the terminal equality substituted out of the QP (AffineQp::eliminate_equalities):
  // preferably the inputs, u(N−1), u(N−2), ... for x(N) = x_h(N) and (u_e, u_sin, u_cos) for
  // (H1), then the harmonic's states. A rank-deficient A_eq keeps the equality rows.
  void eliminate_equalities() {
    std::vector<Index> order;
    for (Index j = N; j-- > 0;) {
      for (Index i = 0; i < m; ++i) order.push_back(iu(j) + i);
    }
    for (Index i = 0; i < 3 * m; ++i) order.push_back(iuh(0) + i);
    for (Index i = 0; i < 3 * n; ++i) order.push_back(ix(0) + i);
    problem.eliminate_equalities(order);
  }

  void allocate_workspaces() {
    pvec = Vector::Zero(np);
    zero_d = Vector::Zero(nd);
    last_d = Vector::Zero(nd);
    w = Vector::Zero(n);
    e_tmp = Vector::Zero(n);
    u_tmp = Vector::Zero(m);
    y_tmp = Vector::Zero(p);
    tmp_n = Vector::Zero(n);
    tmp_m = Vector::Zero(m);
    plan.allocate(result, n, m, N);
    result.y_h = Matrix::Zero(p, T);
    forget_harmonic();
  }

  // Before any solve (and after reset()): the constant harmonic at Z's centre.
  void forget_harmonic() noexcept {
    const Vector& c = center;
    result.x_e = c.head(n);
    result.u_e = c.tail(m);
    result.x_sin = Vector::Zero(n);
    result.x_cos = Vector::Zero(n);
    result.u_sin = Vector::Zero(m);
    result.u_cos = Vector::Zero(m);
    last_d.setZero();
    set_current(last_d);
    shift_pending = false;
  }

  // x_s, u_s = the harmonic at j = 0 and y_h(j), j < T.
  void set_current(const VectorCRef& d) noexcept {
    result.x_s = result.x_e + result.x_cos;
    result.u_s = result.u_e + result.u_cos;
    for (Index j = 0; j < T; ++j) {
      const double t = omega * static_cast<double>(j);
      tmp_n = result.x_e + std::sin(t) * result.x_sin + std::cos(t) * result.x_cos;
      tmp_m = result.u_e + std::sin(t) * result.u_sin + std::cos(t) * result.u_cos;
      result.y_h.col(j).noalias() = model.C() * tmp_n;
      result.y_h.col(j).noalias() += model.D() * tmp_m;
      if (nd > 0) result.y_h.col(j).noalias() += dist.Dd * d;
    }
    result.y_s = result.y_h.col(0);
  }

  // One sample on: (s, c) ← (s cos ω − c sin ω, s sin ω + c cos ω), i.e. x_h(j) ← x_h(j+1).
  static void rotate(Vector& s, Vector& c, double omega, Vector& tmp) noexcept {
    tmp = s;
    s = std::cos(omega) * tmp - std::sin(omega) * c;
    c = std::sin(omega) * tmp + std::cos(omega) * c;
  }
  void shift_harmonic() noexcept {
    rotate(result.x_sin, result.x_cos, omega, tmp_n);
    rotate(result.u_sin, result.u_cos, omega, tmp_m);
    set_current(last_d);
  }

  // The working set of the shifted candidate: rows of x(j+1), u(j+1) → x(j), u(j); facet k of
  // row l ← facet k − M/T (the rotation by ω maps facet k − M/T onto facet k).
  void shift_working_set() noexcept {
    const qp::DenseQpSolution& s = problem.solver->solution();
    guess.y_eq = s.y_eq;
    guess.lam_c.setZero();
    guess.lam_z.setZero();
    for (Index j = 1; j + 1 < N; ++j) {
      guess.lam_c.segment(px_row(j), n) = s.lam_c.segment(px_row(j + 1), n);
    }
    for (Index j = 0; j + 1 < N; ++j) {
      guess.lam_c.segment(pg_row(j), q) = s.lam_c.segment(pg_row(j + 1), q);
      // (The bounds of an eliminated input are a general row.)
      for (Index i = 0; i < m; ++i) {
        problem.set_bound_multiplier(guess, iu(j) + i, problem.bound_multiplier(s, iu(j + 1) + i));
      }
    }
    const Index step = M / T;
    for (Index l = 0; l < nr; ++l) {
      for (Index k = 0; k < M; ++k) {
        guess.lam_c(h_row(l, k)) = s.lam_c(h_row(l, (k - step + M) % M));
      }
    }
    problem.solver->set_warm_start(guess);
  }

  const HarmonicMpcResult& give_up(Status status, const VectorCRef& x, bool x_valid,
                                   const Stopwatch& watch) noexcept {
    shift_harmonic();
    return plan.give_up(result, status, watch, x, x_valid, result.x_s, result.u_s, settings.K, Z, N,
                        e_tmp);
  }

  // Predictions, harmonic parameters and the cost from the solution.
  void read_solution(const VectorCRef& x, const MatrixCRef& r, const VectorCRef& d) noexcept {
    const Vector& z = problem.expand(pvec);
    if (nd > 0) w.noalias() = dist.Bd * d;
    result.x_pred.col(0) = x;
    for (Index j = 0; j < N; ++j) {
      result.u_pred.col(j) = z.segment(iu(j), m);
      result.x_pred.col(j + 1).noalias() = model.A() * result.x_pred.col(j);
      result.x_pred.col(j + 1).noalias() += model.B() * result.u_pred.col(j);
      if (nd > 0) result.x_pred.col(j + 1) += w;
    }
    result.x_e = z.segment(ix(0), n);
    result.x_sin = z.segment(ix(1), n);
    result.x_cos = z.segment(ix(2), n);
    result.u_e = z.segment(iuh(0), m);
    result.u_sin = z.segment(iuh(1), m);
    result.u_cos = z.segment(iuh(2), m);
    last_d = d;
    set_current(d);
    double stage = 0.0, vh = 0.0;
    for (Index j = 0; j < N; ++j) {
      const double t = omega * static_cast<double>(j);
      e_tmp = result.x_pred.col(j) - result.x_e - std::sin(t) * result.x_sin -
              std::cos(t) * result.x_cos;
      u_tmp = result.u_pred.col(j) - result.u_e - std::sin(t) * result.u_sin -
              std::cos(t) * result.u_cos;
      stage += detail::quadratic(settings.Q, e_tmp) + detail::quadratic(settings.R, u_tmp);
    }
    for (Index j = 0; j < T; ++j) {
      y_tmp = result.y_h.col(j) - r.col(j);
      vh += detail::quadratic(settings.S, y_tmp);
    }
    result.offset_cost = vh;
    result.cost = stage + vh + problem.regularisation_cost(z);
  }

  const HarmonicMpcResult& control(const VectorCRef& x, const MatrixCRef& r,
                                   const VectorCRef& d) noexcept {
    Stopwatch watch;
    result.qp = qp::QpInfo{};
    result.cost = 0.0;
    result.offset_cost = 0.0;
    const bool x_valid = x.size() == n && x.allFinite();
    const bool data_valid = r.rows() == p && r.cols() >= T && r.leftCols(T).allFinite() &&
                            d.size() == nd && d.allFinite();
    if (!x_valid || !data_valid) return give_up(Status::InvalidInput, x, x_valid, watch);
    if (!detail::in_state_box(x, Z, settings.tol_state)) {
      return give_up(Status::PrimalInfeasible, x, true, watch);
    }
    pvec.head(n) = x;
    for (Index j = 0; j < T; ++j) pvec.segment(ir(j), p) = r.col(j);
    pvec.tail(nd) = d;
    problem.load(pvec);
    if (shift_pending && settings.shift_warm_start) shift_working_set();
    const Status st = problem.solver->solve(problem.dense);
    result.qp = problem.solver->info();
    shift_pending = st == Status::Optimal;
    if (st != Status::Optimal) return give_up(st, x, true, watch);
    result.status = st;
    read_solution(x, r, d);
    plan.store(result);
    result.solve_time_us = watch.elapsed_us();
    return result;
  }

  model::LinearModel model;
  Constraints Z, Zl;
  HarmonicMpcSettings settings;
  estimation::DisturbanceModel dist;
  Vector center = Z.center_point();
  Matrix Hz;
  Vector hz;
  Index n = 0, m = 0, p = 0, nd = 0, N = 0, T = 0, M = 0, q = 0, nr = 0, nz = 0, np = 0, nc = 0;
  double omega = 0.0, reg = 0.0;
  std::vector<Affine> X;
  detail::AffineQp problem;
  qp::DenseQpSolution guess;
  bool shift_pending = false;
  HarmonicMpcResult result;
  detail::PlanMemory plan;
  Vector pvec, zero_d, last_d, w, e_tmp, u_tmp, y_tmp, tmp_n, tmp_m;
};

HarmonicMpcForTracking::HarmonicMpcForTracking(const model::LinearModel& model,
                                               const Constraints& constraints,
                                               const HarmonicMpcSettings& settings,
                                               const estimation::DisturbanceModel& disturbance)
    : impl_(std::make_unique<Impl>(model, constraints, settings, disturbance)) {}
HarmonicMpcForTracking::~HarmonicMpcForTracking() = default;
HarmonicMpcForTracking::HarmonicMpcForTracking(HarmonicMpcForTracking&&) noexcept = default;
HarmonicMpcForTracking& HarmonicMpcForTracking::operator=(HarmonicMpcForTracking&&) noexcept =
    default;

Index HarmonicMpcForTracking::nx() const noexcept {
  return impl_->n;
}
Index HarmonicMpcForTracking::nu() const noexcept {
  return impl_->m;
}
Index HarmonicMpcForTracking::ny() const noexcept {
  return impl_->p;
}
Index HarmonicMpcForTracking::nd() const noexcept {
  return impl_->nd;
}
Index HarmonicMpcForTracking::preview() const noexcept {
  return impl_->T - 1;
}
const HarmonicMpcResult& HarmonicMpcForTracking::control(const VectorCRef& x, const MatrixCRef& r,
                                                         const VectorCRef& d_hat) noexcept {
  if (d_hat.size() == 0) return impl_->control(x, r, impl_->zero_d);
  return impl_->control(x, r, d_hat);
}
const HarmonicMpcResult& HarmonicMpcForTracking::result() const noexcept {
  return impl_->result;
}
void HarmonicMpcForTracking::reset() noexcept {
  impl_->plan.clear();
  impl_->problem.solver->reset_warm_start();
  impl_->forget_harmonic();
}
Index HarmonicMpcForTracking::horizon() const noexcept {
  return impl_->N;
}
Index HarmonicMpcForTracking::period() const noexcept {
  return impl_->T;
}
Index HarmonicMpcForTracking::facets() const noexcept {
  return impl_->M;
}
const HarmonicMpcSettings& HarmonicMpcForTracking::settings() const noexcept {
  return impl_->settings;
}
Index HarmonicMpcForTracking::qp_variables() const noexcept {
  return impl_->problem.H.rows();
}
Index HarmonicMpcForTracking::qp_equalities() const noexcept {
  return impl_->problem.Aeq.rows();
}
Index HarmonicMpcForTracking::qp_constraints() const noexcept {
  return impl_->problem.Cz.rows();
}
double HarmonicMpcForTracking::regularisation() const noexcept {
  return impl_->reg;
}

sets::Polyhedron HarmonicMpcForTracking::feasible_set_lifted(const Vector& d_hat) const {
  return detail::artificial_feasible_set(impl_->problem, impl_->n, impl_->nd, d_hat, impl_->Z);
}

sets::Polygon HarmonicMpcForTracking::feasible_set(Index i, Index j, const Vector& d_hat) const {
  detail::check_state_pair(i, j, impl_->n);
  return feasible_set_lifted(d_hat).project_2d(i, j);
}

}  // namespace trackmpc::mpc
