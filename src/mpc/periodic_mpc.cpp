#include "trackmpc/mpc/periodic_mpc.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "mpc/affine_qp.hpp"
#include "mpc/common.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/progress.hpp"
#include "trackmpc/core/timer.hpp"
#include "trackmpc/qp/dense_solver.hpp"

namespace trackmpc::mpc {

using detail::Affine;

struct PeriodicMpcForTracking::Impl {
  Impl(const model::LinearModel& mdl, const Constraints& z, const PeriodicMpcSettings& s,
       const estimation::DisturbanceModel& d)
      : model(mdl), Z(z), settings(s), dist(d) {
    const ProgressStage stage("periodic MPC for tracking (N = " + std::to_string(s.horizon) + ")");
    check_settings();
    build_layout();
    build_trajectories();
    build_constraints();
    build_cost();
    if (settings.eliminate_equalities) eliminate_equalities();
    setup_solver();
    allocate_workspaces();
  }

  // Defaults and checks of the settings, constraints and disturbance model (errors name them).
  void check_settings() {
    n = model.n();
    m = model.m();
    p = model.p();
    nd = dist.nd();
    detail::check_artificial_settings(model, Z, settings, dist, 1);
    Zl = Z.scaled(settings.lambda);
  }

  // Offsets of the variables in z, of the data in p and of the inequality row blocks.
  void build_layout() {
    N = settings.horizon;
    T = settings.period;
    q = Z.n_general();
    nz = N * m + n + T * m;
    np = n + p * T + nd;
    nc = (N - 1) * n + N * q + T * (n + q);
  }
  Index iu(Index j) const { return j * m; }                            // u(j), j < N
  Index ixr() const { return N * m; }                                  // x_r(0)
  Index iur(Index j) const { return N * m + n + j * m; }               // u_r(j), j < T
  Index ir(Index j) const { return n + j * p; }                        // r(k+j) in p
  Index id() const { return n + p * T; }                               // d̂ in p
  Index px_row(Index j) const { return (j - 1) * n; }                  // x(j) ∈ X, 1 <= j < N
  Index pg_row(Index j) const { return (N - 1) * n + j * q; }          // H_x x(j) + H_u u(j) <= h
  Index ax_row(Index j) const { return (N - 1) * n + N * q + j * n; }  // x_r(j) ∈ λX
  Index ag_row(Index j) const { return (N - 1) * n + N * q + T * n + j * q; }

  // x(j) (j = 0..N) and x_r(j) (j = 0..T) as affine maps of (z, p), by the dynamics (P1c),
  // (P1d) with the corrected model x⁺ = Ax + Bu + B_d d̂ (the seed's (10)–(11)).
  void build_trajectories() {
    const Matrix& A = model.A();
    const Matrix& B = model.B();
    X.assign(static_cast<std::size_t>(N + 1), Affine{Matrix::Zero(n, nz), Matrix::Zero(n, np)});
    Xr.assign(static_cast<std::size_t>(T + 1), Affine{Matrix::Zero(n, nz), Matrix::Zero(n, np)});
    X[0].P.leftCols(n).setIdentity();
    Xr[0].Z.middleCols(ixr(), n).setIdentity();
    auto step = [&](const Affine& from, Affine& to, Index u_col) {
      to.Z.noalias() = A * from.Z;
      to.Z.middleCols(u_col, m) += B;
      to.P.noalias() = A * from.P;
      if (nd > 0) to.P.middleCols(id(), nd) += dist.Bd;
    };
    for (Index j = 0; j < N; ++j) {
      step(X[static_cast<std::size_t>(j)], X[static_cast<std::size_t>(j + 1)], iu(j));
    }
    for (Index j = 0; j < T; ++j) {
      step(Xr[static_cast<std::size_t>(j)], Xr[static_cast<std::size_t>(j + 1)], iur(j));
    }
  }
  const Affine& x_at(Index j) const { return X[static_cast<std::size_t>(j)]; }
  const Affine& xr_at(Index j) const { return Xr[static_cast<std::size_t>(j)]; }

  // (P1a)–(P1b): the stage cost about the artificial trajectory and the offset cost V_p, then
  // the conditioning of H (AffineQp::condition: the exact equality penalty, reg only if the
  // QP is not strictly convex).
  void build_cost() {
    for (Index j = 0; j < N; ++j) {
      const Index jj = j % T;
      problem.add_cost(x_at(j).Z - xr_at(jj).Z, x_at(j).P - xr_at(jj).P, settings.Q);
      Matrix Eu = Matrix::Zero(m, nz);
      Eu.middleCols(iu(j), m).setIdentity();
      Eu.middleCols(iur(jj), m) -= Matrix::Identity(m, m);
      problem.add_cost(Eu, Matrix::Zero(m, np), settings.R);
    }
    for (Index j = 0; j < T; ++j) {
      Matrix Yz = model.C() * xr_at(j).Z;
      Yz.middleCols(iur(j), m) += model.D();
      Matrix Yp = model.C() * xr_at(j).P;
      Yp.middleCols(ir(j), p) -= Matrix::Identity(p, p);
      if (nd > 0) Yp.middleCols(id(), nd) += dist.Dd;
      problem.add_cost(Yz, Yp, settings.S);
    }
    reg = problem.condition(settings.regularisation);
  }

  // (P1c) Z on (x(j), u(j)), j < N (x(0) is checked in control(), x(N) = x_r(N mod T) ∈ λZ),
  // (P1e) λZ on every (x_r(j), u_r(j)), the equalities (P1d), (P1f) and the variable bounds.
  void build_constraints() {
    problem.allocate(nz, np, 2 * n, nc);
    const Vector no_lb = Vector::Constant(q, -qp::kInf);
    for (Index j = 1; j < N; ++j)
      problem.set_rows(px_row(j), x_at(j).Z, x_at(j).P, Z.x_min, Z.x_max);
    for (Index j = 0; j < N && q > 0; ++j) {
      Matrix Mz = Z.H_x * x_at(j).Z;
      Mz.middleCols(iu(j), m) += Z.H_u;
      problem.set_rows(pg_row(j), Mz, Z.H_x * x_at(j).P, no_lb, Z.h);
    }
    for (Index j = 0; j < T; ++j) {
      problem.set_rows(ax_row(j), xr_at(j).Z, xr_at(j).P, Zl.x_min, Zl.x_max);
      if (q == 0) continue;
      Matrix Mz = Zl.H_x * xr_at(j).Z;
      Mz.middleCols(iur(j), m) += Zl.H_u;
      problem.set_rows(ag_row(j), Mz, Zl.H_x * xr_at(j).P, no_lb, Zl.h);
    }
    // x_r(T) − x_r(0) = 0 and x(N) − x_r(N mod T) = 0.
    problem.set_equalities(0, xr_at(T).Z - xr_at(0).Z, xr_at(T).P - xr_at(0).P);
    problem.set_equalities(n, x_at(N).Z - xr_at(N % T).Z, x_at(N).P - xr_at(N % T).P);
    for (Index j = 0; j < N; ++j) {
      problem.z_lb.segment(iu(j), m) = Z.u_min;
      problem.z_ub.segment(iu(j), m) = Z.u_max;
    }
    for (Index j = 0; j < T; ++j) {
      problem.z_lb.segment(iur(j), m) = Zl.u_min;
      problem.z_ub.segment(iur(j), m) = Zl.u_max;
    }
  }

  // The periodicity (P1d) and the terminal equality (P1f) substituted out of the QP
  // (AffineQp::eliminate_equalities): for each, the last inputs that can satisfy it, u(N−1),
  // u(N−2), ... for (P1f) and u_r(T−1), u_r(T−2), ... for (P1d), so the rows of x(j) and x_r(j)
  // keep their column bands. A rank-deficient A_eq keeps the equality rows.
  void eliminate_equalities() {
    std::vector<Index> order;
    for (Index j = N; j-- > 0;) {
      for (Index i = 0; i < m; ++i) order.push_back(iu(j) + i);
    }
    for (Index j = T; j-- > 0;) {
      for (Index i = 0; i < m; ++i) order.push_back(iur(j) + i);
    }
    for (Index i = 0; i < n; ++i) order.push_back(ixr() + i);
    problem.eliminate_equalities(order);
  }

  void setup_solver() {
    problem.setup(settings.qp, settings.eliminate_equalities);
    guess.resize(problem.dense);
  }

  void allocate_workspaces() {
    pvec = Vector::Zero(np);
    zero_d = Vector::Zero(nd);
    w = Vector::Zero(n);
    e_tmp = Vector::Zero(n);
    u_tmp = Vector::Zero(m);
    y_tmp = Vector::Zero(p);
    dd_tmp = Vector::Zero(p);
    plan.allocate(result, n, m, N);
    result.x_r = Matrix::Zero(n, T);
    result.u_r = Matrix::Zero(m, T);
    result.y_r = Matrix::Zero(p, T);
    xr_tmp = result.x_r;
    ur_tmp = result.u_r;
    yr_tmp = result.y_r;
    result.x_s = Vector::Zero(n);
    result.u_s = Vector::Zero(m);
    result.y_s = Vector::Zero(p);
    forget_artificial();
  }

  // The artificial trajectory before any solve (and after reset()): Z's centre, constant.
  void forget_artificial() noexcept {
    const Vector& c = center;
    for (Index j = 0; j < T; ++j) {
      result.x_r.col(j) = c.head(n);
      result.u_r.col(j) = c.tail(m);
      result.y_r.col(j).noalias() = model.C() * c.head(n);
      result.y_r.col(j).noalias() += model.D() * c.tail(m);
    }
    result.x_s = result.x_r.col(0);
    result.u_s = result.u_r.col(0);
    result.y_s = result.y_r.col(0);
    shift_pending = false;
  }

  // The artificial trajectory one sample on (x_r(j) ← x_r(j+1 mod T)): the fallback's
  // reference when no QP is solved at this sample.
  void shift_artificial() noexcept {
    xr_tmp = result.x_r;
    ur_tmp = result.u_r;
    yr_tmp = result.y_r;
    for (Index j = 0; j < T; ++j) {
      const Index jn = (j + 1) % T;
      result.x_r.col(j) = xr_tmp.col(jn);
      result.u_r.col(j) = ur_tmp.col(jn);
      result.y_r.col(j) = yr_tmp.col(jn);
    }
    result.x_s = result.x_r.col(0);
    result.u_s = result.u_r.col(0);
    result.y_s = result.y_r.col(0);
  }

  // The working set of the shifted candidate: the multipliers of the rows of x(j+1), u(j+1)
  // moved to x(j), u(j) and those of x_r(j+1), u_r(j+1) to x_r(j), u_r(j) (mod T).
  void shift_working_set() noexcept {
    const qp::DenseQpSolution& s = problem.solver->solution();
    guess.y_eq = s.y_eq;
    guess.lam_c.setZero();
    guess.lam_z.setZero();
    for (Index j = 1; j + 1 < N; ++j) {
      guess.lam_c.segment(px_row(j), n) = s.lam_c.segment(px_row(j + 1), n);
    }
    // The bounds of a variable eliminated by eliminate_equalities() are a general row.
    auto move_bounds = [&](Index to, Index from) {
      for (Index i = 0; i < m; ++i) {
        problem.set_bound_multiplier(guess, to + i, problem.bound_multiplier(s, from + i));
      }
    };
    for (Index j = 0; j + 1 < N; ++j) {
      guess.lam_c.segment(pg_row(j), q) = s.lam_c.segment(pg_row(j + 1), q);
      move_bounds(iu(j), iu(j + 1));
    }
    for (Index j = 0; j < T; ++j) {
      const Index jn = (j + 1) % T;
      guess.lam_c.segment(ax_row(j), n) = s.lam_c.segment(ax_row(jn), n);
      guess.lam_c.segment(ag_row(j), q) = s.lam_c.segment(ag_row(jn), q);
      move_bounds(iur(j), iur(jn));
    }
    problem.solver->set_warm_start(guess);
  }

  const PeriodicMpcResult& give_up(Status status, const VectorCRef& x, bool x_valid,
                                   const Stopwatch& watch) noexcept {
    shift_artificial();
    return plan.give_up(result, status, watch, x, x_valid, result.x_s, result.u_s, settings.K, Z, N,
                        e_tmp);
  }

  // The QP's vectors for p = (x, r(k..k+T−1), d̂) (AffineQp::load).
  void load(const VectorCRef& x, const MatrixCRef& r, const VectorCRef& d) noexcept {
    pvec.head(n) = x;
    for (Index j = 0; j < T; ++j) pvec.segment(ir(j), p) = r.col(j);
    pvec.tail(nd) = d;
    problem.load(pvec);
  }

  // out = M a + N b (+ c): the model's small products as plain loops (Eigen's dynamic-size
  // matrix–vector kernel costs more in dispatch than in arithmetic at n, m <= 4; read_solution
  // does 3T of them).
  static void product2(const Matrix& M, const double* a, const Matrix& Nm, const double* b,
                       const double* c, double* out) noexcept {
    const Index rows = M.rows(), na = M.cols(), nb = Nm.cols();
    for (Index i = 0; i < rows; ++i) {
      double v = c != nullptr ? c[i] : 0.0;
      for (Index k = 0; k < na; ++k) v += M(i, k) * a[k];
      for (Index k = 0; k < nb; ++k) v += Nm(i, k) * b[k];
      out[i] = v;
    }
  }

  // Predictions and artificial trajectory from the solution z, and the cost (P1a)–(P1b).
  void read_solution(const VectorCRef& x, const MatrixCRef& r, const VectorCRef& d) noexcept {
    const Vector& z = problem.expand(pvec);
    const Matrix& A = model.A();
    const Matrix& B = model.B();
    const double* wd = nullptr;
    const double* vd = nullptr;
    if (nd > 0) {
      w.noalias() = dist.Bd * d;
      dd_tmp.noalias() = dist.Dd * d;
      wd = w.data();
      vd = dd_tmp.data();
    }
    result.x_pred.col(0) = x;
    for (Index j = 0; j < N; ++j) {
      result.u_pred.col(j) = z.segment(iu(j), m);
      product2(A, result.x_pred.col(j).data(), B, result.u_pred.col(j).data(), wd,
               result.x_pred.col(j + 1).data());
    }
    result.x_r.col(0) = z.segment(ixr(), n);
    double vp = 0.0;
    for (Index j = 0; j < T; ++j) {
      result.u_r.col(j) = z.segment(iur(j), m);
      product2(model.C(), result.x_r.col(j).data(), model.D(), result.u_r.col(j).data(), vd,
               result.y_r.col(j).data());
      y_tmp = result.y_r.col(j) - r.col(j);
      vp += detail::quadratic(settings.S, y_tmp);
      if (j + 1 == T) break;
      product2(A, result.x_r.col(j).data(), B, result.u_r.col(j).data(), wd,
               result.x_r.col(j + 1).data());
    }
    double stage = 0.0;
    for (Index j = 0; j < N; ++j) {
      e_tmp = result.x_pred.col(j) - result.x_r.col(j % T);
      u_tmp = result.u_pred.col(j) - result.u_r.col(j % T);
      stage += detail::quadratic(settings.Q, e_tmp) + detail::quadratic(settings.R, u_tmp);
    }
    result.x_s = result.x_r.col(0);
    result.u_s = result.u_r.col(0);
    result.y_s = result.y_r.col(0);
    result.offset_cost = vp;
    result.cost = stage + vp + problem.regularisation_cost(z);
  }

  const PeriodicMpcResult& control(const VectorCRef& x, const MatrixCRef& r,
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
    load(x, r, d);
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
  PeriodicMpcSettings settings;
  estimation::DisturbanceModel dist;
  Vector center = Z.center_point();
  Index n = 0, m = 0, p = 0, nd = 0, N = 0, T = 0, q = 0, nz = 0, np = 0, nc = 0;
  double reg = 0.0;
  std::vector<Affine> X, Xr;
  detail::AffineQp problem;
  qp::DenseQpSolution guess;
  bool shift_pending = false;
  PeriodicMpcResult result;
  detail::PlanMemory plan;
  Matrix xr_tmp, ur_tmp, yr_tmp;
  Vector pvec, zero_d, w, e_tmp, u_tmp, y_tmp, dd_tmp;
};

PeriodicMpcForTracking::PeriodicMpcForTracking(const model::LinearModel& model,
                                               const Constraints& constraints,
                                               const PeriodicMpcSettings& settings,
                                               const estimation::DisturbanceModel& disturbance)
    : impl_(std::make_unique<Impl>(model, constraints, settings, disturbance)) {}
PeriodicMpcForTracking::~PeriodicMpcForTracking() = default;
PeriodicMpcForTracking::PeriodicMpcForTracking(PeriodicMpcForTracking&&) noexcept = default;
PeriodicMpcForTracking& PeriodicMpcForTracking::operator=(PeriodicMpcForTracking&&) noexcept =
    default;

Index PeriodicMpcForTracking::nx() const noexcept {
  return impl_->n;
}
Index PeriodicMpcForTracking::nu() const noexcept {
  return impl_->m;
}
Index PeriodicMpcForTracking::ny() const noexcept {
  return impl_->p;
}
Index PeriodicMpcForTracking::nd() const noexcept {
  return impl_->nd;
}
Index PeriodicMpcForTracking::preview() const noexcept {
  return impl_->T - 1;
}

const PeriodicMpcResult& PeriodicMpcForTracking::control(const VectorCRef& x, const MatrixCRef& r,
                                                         const VectorCRef& d_hat) noexcept {
  if (d_hat.size() == 0) return impl_->control(x, r, impl_->zero_d);
  return impl_->control(x, r, d_hat);
}
const PeriodicMpcResult& PeriodicMpcForTracking::result() const noexcept {
  return impl_->result;
}
void PeriodicMpcForTracking::reset() noexcept {
  impl_->plan.clear();
  impl_->problem.solver->reset_warm_start();
  impl_->forget_artificial();
}

Index PeriodicMpcForTracking::horizon() const noexcept {
  return impl_->N;
}
Index PeriodicMpcForTracking::period() const noexcept {
  return impl_->T;
}
const PeriodicMpcSettings& PeriodicMpcForTracking::settings() const noexcept {
  return impl_->settings;
}
Index PeriodicMpcForTracking::qp_variables() const noexcept {
  return impl_->problem.H.rows();
}
Index PeriodicMpcForTracking::qp_equalities() const noexcept {
  return impl_->problem.Aeq.rows();
}
Index PeriodicMpcForTracking::qp_constraints() const noexcept {
  return impl_->problem.Cz.rows();
}
double PeriodicMpcForTracking::regularisation() const noexcept {
  return impl_->reg;
}

sets::Polyhedron PeriodicMpcForTracking::feasible_set_lifted(const Vector& d_hat) const {
  return detail::artificial_feasible_set(impl_->problem, impl_->n, impl_->nd, d_hat, impl_->Z);
}

sets::Polygon PeriodicMpcForTracking::feasible_set(Index i, Index j, const Vector& d_hat) const {
  detail::check_state_pair(i, j, impl_->n);
  return feasible_set_lifted(d_hat).project_2d(i, j);
}

}  // namespace trackmpc::mpc
