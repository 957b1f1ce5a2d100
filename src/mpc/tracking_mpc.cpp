#include "trackmpc/mpc/tracking_mpc.hpp"

#include <cmath>
#include <optional>

#include "mpc/common.hpp"
#include "mpc/parametric.hpp"
#include "mpc/qp_backend.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/progress.hpp"
#include "trackmpc/core/timer.hpp"
#include "trackmpc/model/riccati.hpp"
#include "trackmpc/qp/condensing.hpp"

namespace trackmpc::mpc {

namespace {}  // namespace

struct TrackingMpc::Impl {
  Impl(const model::LinearModel& mdl, const Constraints& z, const TrackingMpcSettings& s,
       const estimation::DisturbanceModel& d)
      : model(mdl),
        Z(z),
        settings(s),
        dist(d),
        target(mdl, z, detail::controller_target_settings(s.target, s.lambda), d),
        analysis_target(mdl, z, detail::controller_target_settings(s.target, s.lambda), d) {
    const ProgressStage stage("tracking MPC (N = " + std::to_string(s.horizon) + ")");
    detail::check_horizon_lambda(settings.horizon, settings.lambda);
    detail::check_condensed_size(settings.horizon, model, Z, 0);
    detail::resolve_lqr_weights(model, settings.Q, settings.R, settings.K, settings.P);
    detail::check_preview(settings.preview, settings.horizon, settings.Q_preview, model.p());
    if (settings.terminal == TerminalKind::InvariantSet) {
      inv = reuse_or_build_invariant_set(settings.invariant_set, model, target.parametrisation(), Z,
                                         settings.K, settings.lambda, dist,
                                         settings.max_set_iterations, "settings.invariant_set");
    }
    build_ocp();
    add_preview_hessian();
    ocp.validate();
    {
      const ProgressStage condensing("condensing the QP");
      condenser = qp::Condenser(ocp, dense);
    }
    const ProgressStage solver_setup("setting up the QP solver");
    // The per-sample data as a function of p = (x0, x_r, u_r, θ_r, d̂, window r(k..k+N) when
    // previewing), read off fill_ocp() by the backend's parametric update at set-up (see
    // parametric.hpp).
    const Index n = model.n(), m = model.m(), nt = target.parametrisation().n_theta();
    n_window = settings.preview > 0 ? model.p() * (settings.horizon + 1) : 0;
    pvec = Vector::Zero(2 * n + m + nt + dist.nd() + n_window);
    solver.setup(settings.backend, settings.condensing, ocp, condenser, dense, settings.qp,
                 pvec.size(), [&](const Vector& p) { fill_ocp(p); });
    allocate_workspaces();
  }

  // The OcpQp of (6) (costs without ½, hence the factors 2): matrices and constant bounds.
  void build_ocp() {
    const Index n = model.n(), m = model.m(), N = settings.horizon;
    std::vector<qp::StageDims> dims(static_cast<std::size_t>(N + 1));
    const Index q = Z.n_general();
    for (Index k = 0; k <= N; ++k) {
      auto& dk = dims[static_cast<std::size_t>(k)];
      dk.nx = n;
      dk.nu = k < N ? m : 0;
      dk.ng = k < N ? q : 0;
    }
    Index ng_term = 0;
    if (settings.terminal == TerminalKind::InvariantSet) ng_term = inv->g.size();
    if (settings.terminal == TerminalKind::Equality) ng_term = n;
    dims.back().ng = ng_term;
    ocp = qp::OcpQp(dims);
    for (Index k = 0; k <= N; ++k) {
      const auto sk = static_cast<std::size_t>(k);
      if (k < N) {
        ocp.A[sk] = model.A();
        ocp.B[sk] = model.B();
        ocp.Q[sk] = 2.0 * settings.Q;
        ocp.R[sk] = 2.0 * settings.R;
        ocp.u_lb[sk] = Z.u_min;
        ocp.u_ub[sk] = Z.u_max;
        if (q > 0) {
          ocp.D[sk] = Z.H_x;
          ocp.E[sk] = Z.H_u;
          ocp.g_ub[sk] = Z.h;
        }
      }
      if (k >= 1) {
        ocp.x_lb[sk] = Z.x_min;
        ocp.x_ub[sk] = Z.x_max;
      }
    }
    const auto sN = static_cast<std::size_t>(N);
    if (settings.terminal != TerminalKind::Equality) ocp.Q[sN] = 2.0 * settings.P;
    if (settings.terminal == TerminalKind::InvariantSet) {
      ocp.D[sN] = inv->F_x;
      ocp.g_ub[sN] = inv->g;
    } else if (settings.terminal == TerminalKind::Equality) {
      ocp.D[sN] = Matrix::Identity(n, n);
      ocp.g_lb[sN].setZero();
      ocp.g_ub[sN].setZero();
    }
    ocp.x0 = Vector::Zero(n);
  }

  // The preview cost's constant Hessian (docs/mpc.md "Previewed references"): with
  // y(j) = C x(j) + D u(j), ‖y(j) − ·‖²_{Q_p} adds 2 CᵀQ_pC, 2 DᵀQ_pC and 2 DᵀQ_pD to stage
  // j < N and 2 CᵀQ_pC to stage N (x(N) with the fixed u_r); the r-dependent rest is linear.
  void add_preview_hessian() {
    if (settings.preview == 0) return;
    const Matrix& C = model.C();
    const Matrix& D = model.D();
    const Matrix& Qp = settings.Q_preview;
    const Index N = settings.horizon;
    for (Index k = 0; k <= N; ++k) {
      const auto sk = static_cast<std::size_t>(k);
      ocp.Q[sk] += 2.0 * C.transpose() * Qp * C;
      if (k < N) {
        ocp.S[sk] += 2.0 * D.transpose() * Qp * C;
        ocp.R[sk] += 2.0 * D.transpose() * Qp * D;
      }
    }
  }

  // The preview cost's linear terms for the window in p (set-up only): stage j gets
  // 2 [C D]ᵀ Q_p (D_d d̂ − r(k+j)), stage N 2 CᵀQ_p (D u_r + D_d d̂ − r(k+N)).
  void fill_preview(const Vector& p, const Vector& u_r, const Vector& d) {
    const Index N = settings.horizon, py = model.p(), nd = dist.nd();
    const Matrix& C = model.C();
    const Matrix& D = model.D();
    const Matrix& Qp = settings.Q_preview;
    const Index off = p.size() - n_window;
    for (Index k = 0; k <= N; ++k) {
      const auto sk = static_cast<std::size_t>(k);
      Vector e = -p.segment(off + k * py, py);
      if (nd > 0) e += dist.Dd * d;
      if (k == N) e += D * u_r;
      ocp.q[sk] += 2.0 * C.transpose() * Qp * e;
      if (k < N) ocp.r[sk] += 2.0 * D.transpose() * Qp * e;
    }
  }

  // The per-sample data of the OcpQp for p = (x0, x_r, u_r, θ_r, d̂) (set-up only: allocates).
  void fill_ocp(const Vector& p) {
    const Index n = model.n(), m = model.m(), N = settings.horizon, nd = dist.nd();
    const Index nt = target.parametrisation().n_theta();
    const Vector x_r = p.segment(n, n), u_r = p.segment(2 * n, m);
    const Vector theta = p.segment(2 * n + m, nt), d = p.segment(2 * n + m + nt, nd);
    ocp.x0 = p.head(n);
    for (Index k = 0; k < N; ++k) {
      const auto sk = static_cast<std::size_t>(k);
      ocp.q[sk] = -2.0 * settings.Q * x_r;
      ocp.r[sk] = -2.0 * settings.R * u_r;
      if (nd > 0) ocp.b[sk] = dist.Bd * d;
    }
    const auto sN = static_cast<std::size_t>(N);
    ocp.q[sN].setZero();
    if (settings.terminal != TerminalKind::Equality) ocp.q[sN] = -2.0 * settings.P * x_r;
    if (n_window > 0) fill_preview(p, u_r, d);
    if (settings.terminal == TerminalKind::InvariantSet) {
      // X_f(r): F_x x <= g − F_θ θ_r − F_d d̂ (the slice of Γ at the setpoint).
      ocp.g_ub[sN] = inv->g - inv->F_theta * theta;
      if (nd > 0) ocp.g_ub[sN] -= inv->F_d * d;
    } else if (settings.terminal == TerminalKind::Equality) {
      ocp.g_lb[sN] = x_r;
      ocp.g_ub[sN] = x_r;
    }
  }

  void allocate_workspaces() {
    const Index n = model.n(), m = model.m();
    zero_d = Vector::Zero(dist.nd());
    w = Vector::Zero(n);
    u_tmp = Vector::Zero(m);
    e_tmp = Vector::Zero(n);
    y_tmp = Vector::Zero(model.p());
    plan.allocate(result, n, m, settings.horizon);
    result.x_s = Vector::Zero(n);
    result.u_s = Vector::Zero(m);
    result.y_s = Vector::Zero(model.p());
    // Until a target is solved, the "steady input" fallback uses the centre of Z.
    const Vector c = Z.center_point();
    last_x_r = c.head(n);
    last_u_r = c.tail(m);
    last_y_r = model.C() * last_x_r + model.D() * last_u_r;
  }

  const TrackingMpcResult& give_up(Status status, const VectorCRef& x, bool x_valid,
                                   const Stopwatch& watch) noexcept {
    return plan.give_up(result, status, watch, x, x_valid, result.x_s, result.u_s, settings.K, Z,
                        settings.horizon, e_tmp);
  }

  // r: the target's reference r(k+preview); window: r(k..k+preview) (columns), already of
  // the right shape unless r is empty.
  const TrackingMpcResult& control(const VectorCRef& x, const VectorCRef& r,
                                   const MatrixCRef& window, const VectorCRef& d) noexcept {
    Stopwatch watch;
    const Index n = model.n(), m = model.m(), N = settings.horizon;
    result.qp = qp::QpInfo{};
    result.cost = 0.0;
    const bool x_valid = x.size() == n && x.allFinite();
    const bool data_valid =
        r.size() == model.p() && window.allFinite() && d.size() == dist.nd() && d.allFinite();
    if (!x_valid || !data_valid) {
      result.x_s = last_x_r;
      result.u_s = last_u_r;
      result.y_s = last_y_r;
      return give_up(Status::InvalidInput, x, x_valid, watch);
    }
    const TargetResult& tr = target.solve(r, d);
    result.qp.iterations += tr.iterations;
    if (tr.status != Status::Optimal) {
      result.x_s = last_x_r;
      result.u_s = last_u_r;
      result.y_s = last_y_r;
      result.target_admissible = false;
      return give_up(tr.status, x, true, watch);
    }
    result.x_s = tr.x_s;
    result.u_s = tr.u_s;
    result.y_s = tr.y_s;
    last_x_r = tr.x_s;
    last_u_r = tr.u_s;
    last_y_r = tr.y_s;
    result.target_admissible = tr.admissible;
    // (6c) at j = 0: x itself must satisfy the state box (the OcpQp has no stage-0 state bounds).
    if (!detail::in_state_box(x, Z, settings.tol_state)) {
      return give_up(Status::PrimalInfeasible, x, true, watch);
    }
    // Per-sample data: p = (x, x_r, u_r, θ_r, d̂) → the condensed QP's vectors.
    pvec.head(n) = x;
    pvec.segment(n, n) = result.x_s;
    pvec.segment(2 * n, m) = result.u_s;
    pvec.segment(2 * n + m, tr.theta.size()) = tr.theta;
    pvec.segment(2 * n + m + tr.theta.size(), dist.nd()) = d;
    if (n_window > 0) detail::flatten_window(window, N, pvec.tail(n_window));
    if (dist.nd() > 0) w.noalias() = dist.Bd * d;
    const Status st = solver.solve(pvec, ocp, dense);
    const int target_iterations = result.qp.iterations;
    result.qp = solver.info();
    result.qp.iterations += target_iterations;
    if (st != Status::Optimal) return give_up(st, x, true, watch);
    result.status = st;
    double cost = detail::rollout_stage_cost(model, condenser, solver.z(), x, dist.nd() > 0, w,
                                             result.x_s, result.u_s, settings.Q, settings.R,
                                             result.x_pred, result.u_pred, e_tmp, u_tmp);
    if (settings.terminal != TerminalKind::Equality) {
      e_tmp = result.x_pred.col(N) - result.x_s;
      cost += detail::quadratic(settings.P, e_tmp);
    }
    if (n_window > 0) {
      cost += detail::preview_cost(model, dist.Dd, dist.nd() > 0, d, result.x_pred, result.u_pred,
                                   result.u_s, window, settings.Q_preview, y_tmp);
    }
    result.cost = cost;
    plan.store(result);
    result.solve_time_us = watch.elapsed_us();
    return result;
  }

  Vector d_or_zero(const Vector& d) const { return detail::disturbance_or_zero(d, zero_d); }

  const TargetResult& setup_target(const Vector& r, const Vector& d) {
    check_size(r, model.p(), "r");
    check_finite(r, "r");
    // The analysis functions are const: they use their own target calculator, so that they
    // leave the real-time one's warm start and result untouched.
    const TargetResult& tr = analysis_target.solve(r, d);
    if (tr.status != Status::Optimal) {
      throw InfeasibleError("r: the steady-state target problem (5) has no solution (" +
                            std::string(trackmpc::to_string(tr.status)) + ")");
    }
    return tr;
  }

  sets::Polyhedron feasible_set_lifted(const Vector& r, const Vector& d_in) {
    const Vector d = d_or_zero(d_in);
    const TargetResult& tr = setup_target(r, d);
    const Index n = model.n(), N = settings.horizon;
    Vector wv = Vector::Zero(n);
    if (dist.nd() > 0) wv = dist.Bd * d;
    Matrix Phi, Gam;
    Vector c;
    detail::LiftedRows rows = detail::stage_rows(model, Z, N, wv, 0, Phi, Gam, c);
    Matrix XN(n, Phi.cols() + Gam.cols());
    XN << Phi, Gam;
    if (settings.terminal == TerminalKind::InvariantSet) {
      Vector rhs = inv->g - inv->F_theta * tr.theta - inv->F_x * c;
      if (dist.nd() > 0) rhs -= inv->F_d * d;
      rows.append(inv->F_x * XN, rhs);
    } else if (settings.terminal == TerminalKind::Equality) {
      rows.append_eq(XN, tr.x_s - c);
    }
    return sets::Polyhedron(rows.G, rows.h, rows.G_eq, rows.h_eq);
  }

  model::LinearModel model;
  Constraints Z;
  TrackingMpcSettings settings;
  estimation::DisturbanceModel dist;
  SteadyStateTarget target;
  SteadyStateTarget analysis_target;
  std::shared_ptr<const InvariantSetForTracking> inv;
  qp::OcpQp ocp;
  qp::Condenser condenser;
  qp::DenseQp dense;
  detail::QpBackend solver;
  Vector pvec;
  TrackingMpcResult result;
  detail::PlanMemory plan;
  Vector zero_d, w, u_tmp, e_tmp, y_tmp, last_x_r, last_u_r, last_y_r, empty;
  Matrix empty_window;
  Index n_window = 0;  ///< p·(N+1) with preview, else 0
};

TrackingMpc::TrackingMpc(const model::LinearModel& model, const Constraints& constraints,
                         const TrackingMpcSettings& settings,
                         const estimation::DisturbanceModel& disturbance)
    : impl_(std::make_unique<Impl>(model, constraints, settings, disturbance)) {}
TrackingMpc::~TrackingMpc() = default;
Index TrackingMpc::nx() const noexcept {
  return impl_->model.n();
}
Index TrackingMpc::nu() const noexcept {
  return impl_->model.m();
}
Index TrackingMpc::ny() const noexcept {
  return impl_->model.p();
}
Index TrackingMpc::nd() const noexcept {
  return impl_->dist.nd();
}
TrackingMpc::TrackingMpc(TrackingMpc&&) noexcept = default;
TrackingMpc& TrackingMpc::operator=(TrackingMpc&&) noexcept = default;

const TrackingMpcResult& TrackingMpc::control(const VectorCRef& x, const MatrixCRef& r,
                                              const VectorCRef& d_hat) noexcept {
  // A window of the wrong shape (fewer than 1 + preview columns) reaches Impl::control as an
  // empty r (InvalidInput there); extra columns are ignored.
  const Index h = impl_->settings.preview;
  if (r.cols() < 1 + h || r.rows() != impl_->model.p())
    return impl_->control(x, impl_->empty, impl_->empty_window, impl_->zero_d);
  if (d_hat.size() == 0) return impl_->control(x, r.col(h), r.leftCols(1 + h), impl_->zero_d);
  return impl_->control(x, r.col(h), r.leftCols(1 + h), d_hat);
}

Index TrackingMpc::preview() const noexcept {
  return impl_->settings.preview;
}

const TrackingMpcResult& TrackingMpc::result() const noexcept {
  return impl_->result;
}
void TrackingMpc::reset() noexcept {
  impl_->plan.clear();
  impl_->solver.reset_warm_start();
}

sets::Polyhedron TrackingMpc::terminal_set(const Vector& r, const Vector& d_hat) const {
  if (!impl_->inv) {
    throw InvalidArgument("terminal_set", "only TerminalKind::InvariantSet has a terminal set");
  }
  const Vector d = impl_->d_or_zero(d_hat);
  const TargetResult& tr = impl_->setup_target(r, d);
  Vector rhs = impl_->inv->g - impl_->inv->F_theta * tr.theta;
  if (impl_->dist.nd() > 0) rhs -= impl_->inv->F_d * d;
  return sets::Polyhedron(impl_->inv->F_x, rhs).remove_redundant();
}

sets::Polyhedron TrackingMpc::feasible_set_lifted(const Vector& r, const Vector& d_hat) const {
  return impl_->feasible_set_lifted(r, d_hat);
}

sets::Polygon TrackingMpc::feasible_set(const Vector& r, Index i, Index j,
                                        const Vector& d_hat) const {
  const Index n = impl_->model.n();
  if (i < 0 || i >= n || j < 0 || j >= n || i == j) {
    throw InvalidArgument("(i, j)",
                          "expected two different state indices in [0, " + std::to_string(n) + ")");
  }
  return impl_->feasible_set_lifted(r, d_hat).project_2d(i, j);
}

bool TrackingMpc::is_feasible(const Vector& x, const Vector& r, const Vector& d_hat) const {
  const Index n = impl_->model.n();
  check_size(x, n, "x");
  check_finite(x, "x");
  return detail::has_completion(impl_->feasible_set_lifted(r, d_hat), x);
}

Index TrackingMpc::horizon() const noexcept {
  return impl_->settings.horizon;
}
const Matrix& TrackingMpc::K() const noexcept {
  return impl_->settings.K;
}
const Matrix& TrackingMpc::P() const noexcept {
  return impl_->settings.P;
}
qp::Condensing TrackingMpc::condensing() const noexcept {
  return impl_->solver.condensing();
}
qp::Backend TrackingMpc::backend() const noexcept {
  return impl_->solver.kind();
}
const TrackingMpcSettings& TrackingMpc::settings() const noexcept {
  return impl_->settings;
}
SteadyStateTarget& TrackingMpc::target() noexcept {
  return impl_->target;
}
std::shared_ptr<const InvariantSetForTracking> TrackingMpc::shared_invariant_set() const noexcept {
  return impl_->inv;
}
const InvariantSetForTracking& TrackingMpc::invariant_set() const {
  if (!impl_->inv) {
    throw InvalidArgument("invariant_set", "only TerminalKind::InvariantSet computes Γ");
  }
  return *impl_->inv;
}

}  // namespace trackmpc::mpc
