#include "trackmpc/mpc/mpc_for_tracking.hpp"

#include <Eigen/Cholesky>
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

const char* to_string(OffsetCost kind) noexcept {
  switch (kind) {
    case OffsetCost::StateQuadratic: return "state quadratic";
    case OffsetCost::OutputQuadratic: return "output quadratic";
    case OffsetCost::StateOneNorm: return "state 1-norm";
    case OffsetCost::StateInfNorm: return "state inf-norm";
  }
  return "unknown";
}

namespace {
bool uses_state_target(OffsetCost k) {
  return k != OffsetCost::OutputQuadratic;
}

// Variable layout of one stage of the OcpQp: state = [x; θ (k >= 1)], input = [u; θ (k = 0);
// t (k = N−1)]. Offsets into the stacked vector s = [state; input].
struct StageLayout {
  Index nx = 0, nu = 0;
  Index x = 0, u = 0, theta = 0, t = -1;
};
}  // namespace

struct MpcForTracking::Impl {
  Impl(const model::LinearModel& mdl, const Constraints& z, const MpcForTrackingSettings& s,
       const estimation::DisturbanceModel& d)
      : model(mdl),
        Z(z),
        settings(s),
        dist(d),
        target(mdl, z, detail::controller_target_settings(s.target, s.lambda), d) {
    const ProgressStage stage("MPC for tracking (N = " + std::to_string(s.horizon) + ")");
    resolve_settings();
    build_layout();
    allocate_ocp();
    for (Index k = 0; k <= settings.horizon; ++k) {
      stage_cost(k);
      stage_constraints(k);
    }
    terminal_constraint();
    {
      const ProgressStage condensing("condensing the QP");
      condense();
    }
    {
      const ProgressStage solver_setup("setting up the QP solver");
      setup_solver();
    }
    allocate_workspaces();
  }

  // Defaults and checks of the settings, Γ for the invariant-set terminal, epigraph sizes.
  void resolve_settings() {
    const Index n = model.n(), m = model.m(), p = model.p();
    const SteadyStateParametrisation& par = target.parametrisation();
    detail::check_horizon_lambda(settings.horizon, settings.lambda);
    detail::check_condensed_size(settings.horizon, model, Z, par.n_theta());
    if (settings.terminal == TerminalKind::None) {
      throw InvalidArgument("settings.terminal",
                            "the MPC for tracking needs a terminal constraint (8e): expected "
                            "invariant set or equality, got none");
    }
    if (par.n_theta() == 0) {
      throw InvalidArgument("model",
                            "the system has no steady state other than (0, 0) "
                            "(ker[A−I, B] = {0}): nothing to track");
    }
    detail::resolve_lqr_weights(model, settings.Q, settings.R, settings.K, settings.P);
    detail::check_preview(settings.preview, settings.horizon, settings.Q_preview, p);
    n_window = settings.preview > 0 ? p * (settings.horizon + 1) : 0;
    if (settings.T.size() == 0) settings.T = 100.0 * settings.P;
    if (settings.Q_s.size() == 0) settings.Q_s = 100.0 * Matrix::Identity(p, p);
    if (settings.R_s.size() == 0) settings.R_s = Matrix::Identity(m, m);
    detail::check_weight(settings.T, n, "settings.T");
    detail::check_weight(settings.Q_s, p, "settings.Q_s");
    detail::check_weight(settings.R_s, m, "settings.R_s", false);
    if (!(settings.alpha > 0.0) || !std::isfinite(settings.alpha)) {
      throw InvalidArgument("settings.alpha", "expected a finite value > 0");
    }
    if (!(settings.epigraph_regularisation > 0.0)) {
      throw InvalidArgument("settings.epigraph_regularisation", "expected a value > 0");
    }
    if (settings.terminal == TerminalKind::InvariantSet) {
      inv = reuse_or_build_invariant_set(settings.invariant_set, model, par, terminal_set_of_z(),
                                         settings.K, settings.lambda, dist,
                                         settings.max_set_iterations, "settings.invariant_set");
    }
    ne = settings.offset == OffsetCost::StateOneNorm   ? n
         : settings.offset == OffsetCost::StateInfNorm ? 1
                                                       : 0;
    ke = settings.horizon - 1;
  }

  // The constraint set Γ is built for: Z, or settings.terminal_constraints after checking
  // Z_f ⊆ Z (then Γ ⊆ the maximal invariant set for tracking of Z, still admissible).
  const Constraints& terminal_set_of_z() const {
    const Constraints& zf = settings.terminal_constraints;
    if (zf.x_min.size() == 0) return Z;
    const char* name = "settings.terminal_constraints";
    try {
      zf.validate(model.n(), model.m());
    } catch (const Error& e) {
      throw InvalidArgument(name, std::string("expected a valid constraint set Z_f: ") + e.what());
    }
    Matrix Hf, Hz;
    Vector hf, hz;
    zf.stacked(Hf, hf);
    Z.stacked(Hz, hz);
    if (!sets::Polyhedron(Hf, hf).is_subset_of(sets::Polyhedron(Hz, hz))) {
      throw InvalidArgument(name, "expected Z_f ⊆ Z (every (x, u) of Z_f inside the constraints)");
    }
    return zf;
  }

  // Variable layout of each stage: state [x; θ (k >= 1)], input [u; θ (k = 0); t (k = N−1)].
  void build_layout() {
    const Index n = model.n(), m = model.m(), N = settings.horizon;
    const Index nt = target.parametrisation().n_theta();
    layout.resize(static_cast<std::size_t>(N + 1));
    for (Index k = 0; k <= N; ++k) {
      StageLayout& L = layout[static_cast<std::size_t>(k)];
      L.x = 0;
      if (k == 0) {
        L.nx = n;
        L.u = n;
        L.theta = n + m;
        L.nu = m + nt;
      } else {
        L.nx = n + nt;
        L.theta = n;
        L.u = n + nt;
        L.nu = k < N ? m : 0;
      }
      if (ne > 0 && k == ke) {
        L.t = L.nx + L.nu;
        L.nu += ne;
      }
    }
  }

  // The OcpQp's dimensions: rows of Z at stages k < N, epigraph rows at k = N−1, the terminal
  // rows (Γ, or the steady-state equations and λZ on θ) at k = N.
  void allocate_ocp() {
    const Index n = model.n(), m = model.m(), N = settings.horizon;
    Zl = Z.scaled(settings.lambda);
    const Index q = Z.n_general();
    std::vector<qp::StageDims> dims(static_cast<std::size_t>(N + 1));
    for (Index k = 0; k <= N; ++k) {
      const auto sk = static_cast<std::size_t>(k);
      dims[sk].nx = layout[sk].nx;
      dims[sk].nu = layout[sk].nu;
      dims[sk].ng = (k < N ? q : 0) + (ne > 0 && k == ke ? 2 * n : 0);
    }
    n_term = settings.terminal == TerminalKind::InvariantSet ? inv->g.size() : n + (n + m) + q;
    dims.back().ng += n_term;
    ocp = qp::OcpQp(dims);
    lin_d.resize(static_cast<std::size_t>(N + 1));
    lin_pre.resize(static_cast<std::size_t>(N + 1));
  }

  // Stage k's Hessian [Q Sᵀ; S R] and the d-map of its linear term (lin_d), at k = N with the
  // terminal cost and V_O on θ (lin_ref: the reference map of V_O's linear term).
  void stage_cost(Index k) {
    const SteadyStateParametrisation& par = target.parametrisation();
    const Index n = model.n(), m = model.m(), N = settings.horizon;
    const Index nt = par.n_theta(), nd = par.n_d();
    const auto sk = static_cast<std::size_t>(k);
    const StageLayout& L = layout[sk];
    const Index ns = L.nx + L.nu;
    const Matrix& Mx = par.M_x();
    const Matrix& Mu = par.M_u();
    Matrix Hs = Matrix::Zero(ns, ns);
    Matrix Ld = Matrix::Zero(ns, nd);
    if (k < N) {
      // e = [x − M_xθ; u − M_uθ] − [G_x; G_u] d  (stage cost of (8), theory.md A.3)
      Matrix W = Matrix::Zero(n + m, n + m);
      W.topLeftCorner(n, n) = settings.Q;
      W.bottomRightCorner(m, m) = settings.R;
      Matrix Gxu(n + m, nd);
      Gxu << par.G_x(), par.G_u();
      Matrix E = Matrix::Zero(n + m, ns);
      E.block(0, L.x, n, n).setIdentity();
      E.block(0, L.theta, n, nt) = -Mx;
      E.block(n, L.u, m, m).setIdentity();
      E.block(n, L.theta, m, nt) = -Mu;
      Hs = 2.0 * E.transpose() * W * E;
      Ld = -2.0 * E.transpose() * W * Gxu;
      if (L.t >= 0) {
        Hs.block(L.t, L.t, ne, ne) =
            2.0 * settings.epigraph_regularisation * settings.alpha * Matrix::Identity(ne, ne);
        ocp.r[sk].segment(L.t - L.nx, ne).setConstant(settings.alpha);
      }
    } else {
      // Terminal cost ‖x − x_s‖²_P (invariant set only) and V_O on θ.
      Matrix E = Matrix::Zero(n, ns);
      E.block(0, L.x, n, n).setIdentity();
      E.block(0, L.theta, n, nt) = -Mx;
      if (settings.terminal == TerminalKind::InvariantSet) {
        Hs = 2.0 * E.transpose() * settings.P * E;
        Ld = -2.0 * E.transpose() * settings.P * par.G_x();
      }
      auto Ht = Hs.block(L.theta, L.theta, nt, nt);
      auto Ldt = Ld.middleRows(L.theta, nt);
      if (settings.offset == OffsetCost::StateQuadratic) {
        Ht += 2.0 * Mx.transpose() * settings.T * Mx;
        Ldt += 2.0 * Mx.transpose() * settings.T * par.G_x();
        lin_ref = -2.0 * Mx.transpose() * settings.T;  // times x_t
      } else if (settings.offset == OffsetCost::OutputQuadratic) {
        const Matrix& Nt = par.N_theta();
        Ht += 2.0 * (Nt.transpose() * settings.Q_s * Nt + Mu.transpose() * settings.R_s * Mu);
        Ldt += 2.0 * (Nt.transpose() * settings.Q_s * par.N_d() +
                      Mu.transpose() * settings.R_s * par.G_u());
        lin_ref = -2.0 * Nt.transpose() * settings.Q_s;  // times r
      } else {
        lin_ref = Matrix::Zero(nt, n);
      }
    }
    if (n_window > 0) add_preview_cost(k, Hs, Ld);
    // Split [state; input] into Q, S, R and the d-maps of q, r.
    ocp.Q[sk] = Hs.topLeftCorner(L.nx, L.nx);
    ocp.S[sk] = Hs.bottomLeftCorner(L.nu, L.nx);
    ocp.R[sk] = Hs.bottomRightCorner(L.nu, L.nu);
    lin_d[sk] = Ld;
  }

  // The preview cost of stage k (docs/mpc.md "Previewed references") on s = [state; input]:
  // ‖E s + F d̂ − r(k+j)‖²_{Q_p} with y(j) = E s + F d̂ the predicted output, E = [C, D] on
  // (x, u) and F = D_d for j < N, E = [C, D M_u] on (x, θ) and F = D G_u + D_d at j = N
  // (x(N) with the artificial steady input u_s = M_uθ + G_u d̂). Adds 2EᵀQ_pE to the Hessian,
  // 2EᵀQ_pF to the d-map of the linear term, and lin_pre = −2EᵀQ_p (times r(k+j)).
  void add_preview_cost(Index k, Matrix& Hs, Matrix& Ld) {
    const SteadyStateParametrisation& par = target.parametrisation();
    const Index n = model.n(), m = model.m(), p = model.p(), nd = par.n_d();
    const auto sk = static_cast<std::size_t>(k);
    const StageLayout& L = layout[sk];
    Matrix E = Matrix::Zero(p, Hs.rows());
    E.block(0, L.x, p, n) = model.C();
    Matrix F = Matrix::Zero(p, nd);
    if (nd > 0) F = dist.Dd;
    if (k < settings.horizon) {
      E.block(0, L.u, p, m) = model.D();
    } else {
      E.block(0, L.theta, p, par.n_theta()) = model.D() * par.M_u();
      if (nd > 0) F += model.D() * par.G_u();
    }
    const Matrix& Qp = settings.Q_preview;
    Hs += 2.0 * E.transpose() * Qp * E;
    if (nd > 0) Ld += 2.0 * E.transpose() * Qp * F;
    lin_pre[sk] = -2.0 * E.transpose() * Qp;
  }

  // Stage k's dynamics (θ carried as a constant state), the boxes of Z and its general rows,
  // and at k = N−1 the epigraph rows of the norm offset costs.
  void stage_constraints(Index k) {
    const SteadyStateParametrisation& par = target.parametrisation();
    const Index n = model.n(), m = model.m(), N = settings.horizon, nt = par.n_theta();
    const Index q = Z.n_general();
    const auto sk = static_cast<std::size_t>(k);
    const StageLayout& L = layout[sk];
    if (k < N) {
      ocp.A[sk] = Matrix::Zero(layout[sk + 1].nx, L.nx);
      ocp.A[sk].block(0, 0, n, n) = model.A();
      if (k >= 1) ocp.A[sk].block(n, n, nt, nt).setIdentity();
      ocp.B[sk] = Matrix::Zero(layout[sk + 1].nx, L.nu);
      ocp.B[sk].block(0, 0, n, m) = model.B();
      if (k == 0) ocp.B[sk].block(n, m, nt, nt).setIdentity();
      ocp.u_lb[sk].head(m) = Z.u_min;
      ocp.u_ub[sk].head(m) = Z.u_max;
    }
    if (k >= 1) {
      ocp.x_lb[sk].head(n) = Z.x_min;
      ocp.x_ub[sk].head(n) = Z.x_max;
    }
    // General rows of Z on (x, u), stage k < N.
    Index row = 0;
    if (k < N && q > 0) {
      ocp.D[sk].block(0, 0, q, n) = Z.H_x;
      ocp.E[sk].block(0, L.u - L.nx, q, m) = Z.H_u;
      ocp.g_ub[sk].head(q) = Z.h;
      row = q;
    }
    if (L.t >= 0) {
      // Epigraph rows: M_xθ − t <= x_t − G_x d,  M_xθ + t >= x_t − G_x d.
      epi_row = row;
      const Matrix& Mx = par.M_x();
      Matrix Tm = ne == n ? Matrix(Matrix::Identity(n, n)) : Matrix(Matrix::Ones(n, 1));
      for (int side = 0; side < 2; ++side) {
        const Index r0 = row + side * n;
        if (L.theta < L.nx) {
          ocp.D[sk].block(r0, L.theta, n, nt) = Mx;
        } else {
          ocp.E[sk].block(r0, L.theta - L.nx, n, nt) = Mx;
        }
        ocp.E[sk].block(r0, L.t - L.nx, n, ne) = side == 0 ? Matrix(-Tm) : Tm;
      }
    }
  }

  // Terminal constraint (8e) at stage N: (x(N), θ) ∈ Γ, or x(N) = M_xθ and M_θθ ∈ λZ.
  void terminal_constraint() {
    const SteadyStateParametrisation& par = target.parametrisation();
    const Index n = model.n(), m = model.m(), N = settings.horizon, nt = par.n_theta();
    const Index q = Z.n_general();
    const auto sN = static_cast<std::size_t>(N);
    const Index r0 = ocp.dims[sN].ng - n_term;
    term_row = r0;
    if (settings.terminal == TerminalKind::InvariantSet) {
      ocp.D[sN].block(r0, 0, n_term, n) = inv->F_x;
      ocp.D[sN].block(r0, n, n_term, nt) = inv->F_theta;
      ocp.g_ub[sN].segment(r0, n_term) = inv->g;
      return;
    }
    // x(N) − M_xθ = G_x d̂ ; M_θθ + G_d d̂ ∈ λZ.
    const Matrix& Mx = par.M_x();
    ocp.D[sN].block(r0, 0, n, n).setIdentity();
    ocp.D[sN].block(r0, n, n, nt) = -Mx;
    ocp.g_lb[sN].segment(r0, n).setZero();
    ocp.g_ub[sN].segment(r0, n).setZero();
    ocp.D[sN].block(r0 + n, n, n + m, nt) = par.M_theta();
    lam_lb.resize(n + m);
    lam_ub.resize(n + m);
    lam_lb << Zl.x_min, Zl.u_min;
    lam_ub << Zl.x_max, Zl.u_max;
    ocp.g_lb[sN].segment(r0 + n, n + m) = lam_lb;
    ocp.g_ub[sN].segment(r0 + n, n + m) = lam_ub;
    if (q > 0) {
      ocp.D[sN].block(r0 + 2 * n + m, n, q, nt) = Zl.H_x * Mx + Zl.H_u * par.M_u();
      ocp.g_ub[sN].segment(r0 + 2 * n + m, q) = Zl.h;
    }
    Gd_rows = Matrix(n + m + q, par.n_d());
    Gd_rows.topRows(n + m) = par.G_d();
    if (q > 0) Gd_rows.bottomRows(q) = Zl.H_x * par.G_x() + Zl.H_u * par.G_u();
  }

  // Validates and condenses the OcpQp; θ enters only through the stage and offset costs, so if
  // they leave the condensed Hessian singular (e.g. inputs with B v = 0) θ is regularised
  // (documented in the settings) — in the OcpQp, so that every backend solves the same QP.
  // Singular means: the Cholesky test of the dense solver fails (a pivot below 1e-14·max H_ii).
  // Not λ_min <= 1e-11·λ_max, which long horizons meet while H is well positive definite
  // (issue 16: N = 600 on the seed's double integrator has λ_min = 0.135, λ_max = 2.6e10, and
  // the ρ = 1e-9·λ_max = 26 it added pulled θ to 0: a wrong steady state, certified by every
  // backend because it was the exact optimum of the regularised QP). ρ is relative to the
  // θ block of H (which grows with N as the stage costs of θ do), not to the whole of H.
  void condense() {
    const Index n = model.n(), N = settings.horizon, nt = target.parametrisation().n_theta();
    ocp.x0 = Vector::Zero(n);
    ocp.validate();
    condenser = qp::Condenser(ocp, dense);
    const Eigen::LLT<Matrix> llt(dense.H);
    const double hmax = std::max(1.0, dense.H.diagonal().cwiseAbs().maxCoeff());
    const bool singular = llt.info() != Eigen::Success ||
                          !(llt.matrixLLT().diagonal().array().square().minCoeff() > 1e-13 * hmax);
    if (singular) {
      const Index t0 = condenser.input_offset(0) + model.m();
      const double tmax = std::max(1.0, dense.H.diagonal().segment(t0, nt).cwiseAbs().maxCoeff());
      const double reg = std::max(settings.theta_regularisation, 1e-9 * tmax);
      const auto sN = static_cast<std::size_t>(N);
      ocp.Q[sN].block(n, n, nt, nt) += 2.0 * reg * Matrix::Identity(nt, nt);
      theta_reg = reg;
      condenser = qp::Condenser(ocp, dense);
    }
  }

  // The per-sample data p = (x, x_t or r, d̂) → the QP's data (parametric.hpp), and the solver
  // of settings.backend (qp_backend.hpp).
  void setup_solver() {
    const Index n = model.n(), N = settings.horizon, nd = target.parametrisation().n_d();
    ref_vec = Vector::Zero(lin_ref.cols());
    lin_buf.resize(static_cast<std::size_t>(N + 1));
    base_r.resize(static_cast<std::size_t>(N + 1));
    for (Index k = 0; k <= N; ++k) {
      const auto sk = static_cast<std::size_t>(k);
      lin_buf[sk] = Vector::Zero(layout[sk].nx + layout[sk].nu);
      base_r[sk] = ocp.r[sk];
    }
    xt_shift = Vector::Zero(n);
    if (settings.terminal == TerminalKind::Equality) shift_l = Vector::Zero(Gd_rows.rows());
    const Index nr = ref_vec.size();
    pvec = Vector::Zero(n + nr + nd + n_window);
    solver.setup(
        settings.backend, settings.condensing, ocp, condenser, dense, settings.qp, pvec.size(),
        [&](const Vector& p) {
          fill_ocp(p.head(n), p.segment(n, nr), p.segment(n + nr, nd), p.tail(n_window));
        },
        settings.qp_coordinates);
  }

  void allocate_workspaces() {
    const Index n = model.n(), m = model.m(), p = model.p();
    zero_d = Vector::Zero(target.parametrisation().n_d());
    w = Vector::Zero(n);
    e_tmp = Vector::Zero(n);
    u_tmp = Vector::Zero(m);
    y_tmp = Vector::Zero(p);
    plan.allocate(result, n, m, settings.horizon);
    result.y_s = Vector::Zero(p);
    result.theta = Vector::Zero(target.parametrisation().n_theta());
    result.x_t = Vector::Zero(n);
    const Vector c = Z.center_point();
    result.x_s = c.head(n);
    result.u_s = c.tail(m);
    result.y_s = model.C() * result.x_s + model.D() * result.u_s;
  }

  // Writes the per-sample data of the OcpQp for x0 = x, reference data `ref` (x_t or r), d̂
  // and the flattened preview window r(k..k+N) (empty without preview) (set-up only: the
  // backend reads its parametric update off this function).
  void fill_ocp(const VectorCRef& x, const VectorCRef& ref, const VectorCRef& d,
                const VectorCRef& window) {
    const SteadyStateParametrisation& par = target.parametrisation();
    const Index n = model.n(), m = model.m(), N = settings.horizon, nd = par.n_d();
    (void)m;
    Vector w = Vector::Zero(n);
    ocp.x0 = x;
    if (nd > 0) w = dist.Bd * d;
    for (Index k = 0; k <= N; ++k) {
      const auto sk = static_cast<std::size_t>(k);
      const StageLayout& L = layout[sk];
      if (nd > 0) {
        lin_buf[sk].noalias() = lin_d[sk] * d;
      } else {
        lin_buf[sk].setZero();
      }
      if (k == N) lin_buf[sk].segment(L.theta, lin_ref.rows()).noalias() += lin_ref * ref;
      if (n_window > 0) {
        lin_buf[sk].noalias() += lin_pre[sk] * window.segment(k * model.p(), model.p());
      }
      ocp.q[sk] = lin_buf[sk].head(L.nx);
      if (L.nu > 0) {
        ocp.r[sk] = lin_buf[sk].tail(L.nu);
        ocp.r[sk] += base_r[sk];
      }
      if (k < N) {
        ocp.b[sk].head(n) = w;
      }
      if (L.t >= 0) {
        // Epigraph bounds around x_t − G_x d̂.
        xt_shift = ref;
        if (nd > 0) xt_shift.noalias() -= par.G_x() * d;
        ocp.g_ub[sk].segment(epi_row, n) = xt_shift;
        ocp.g_lb[sk].segment(epi_row + n, n) = xt_shift;
      }
    }
    if (nd > 0) {
      const auto sN = static_cast<std::size_t>(N);
      if (settings.terminal == TerminalKind::InvariantSet) {
        ocp.g_ub[sN].segment(term_row, n_term) = inv->g;
        ocp.g_ub[sN].segment(term_row, n_term).noalias() -= inv->F_d * d;
      } else {
        xt_shift.noalias() = par.G_x() * d;
        ocp.g_lb[sN].segment(term_row, n) = xt_shift;
        ocp.g_ub[sN].segment(term_row, n) = xt_shift;
        shift_l.noalias() = Gd_rows * d;
        const Index nm = n + m, q = Zl.n_general();
        ocp.g_lb[sN].segment(term_row + n, nm) = lam_lb - shift_l.head(nm);
        ocp.g_ub[sN].segment(term_row + n, nm) = lam_ub - shift_l.head(nm);
        if (q > 0) ocp.g_ub[sN].segment(term_row + n + nm, q) = Zl.h - shift_l.tail(q);
      }
    }
  }

  const MpcForTrackingResult& give_up(Status status, const VectorCRef& x, bool x_valid,
                                      const Stopwatch& watch) noexcept {
    return plan.give_up(result, status, watch, x, x_valid, result.x_s, result.u_s, settings.K, Z,
                        settings.horizon, e_tmp);
  }

  // r: the reference of V_O and x_t, r(k+preview); window: r(k..k+preview) (columns), already
  // of the right shape unless r is empty.
  const MpcForTrackingResult& control(const VectorCRef& x, const VectorCRef& r,
                                      const MatrixCRef& window, const VectorCRef& d) noexcept {
    Stopwatch watch;
    const SteadyStateParametrisation& par = target.parametrisation();
    const Index n = model.n(), m = model.m(), N = settings.horizon, nd = par.n_d();
    result.qp = qp::QpInfo{};
    result.cost = 0.0;
    result.offset_cost = 0.0;
    const bool x_valid = x.size() == n && x.allFinite();
    const bool data_valid =
        r.size() == model.p() && window.allFinite() && d.size() == nd && d.allFinite();
    if (!x_valid || !data_valid) {
      return give_up(Status::InvalidInput, x, x_valid, watch);
    }
    if (uses_state_target(settings.offset)) {
      const TargetResult& tr = target.solve(r, d);
      result.qp.iterations += tr.iterations;
      if (tr.status != Status::Optimal) {
        return give_up(tr.status, x, true, watch);
      }
      result.x_t = tr.x_s;
      ref_vec = tr.x_s;
    } else {
      ref_vec = r;
    }
    if (!detail::in_state_box(x, Z, settings.tol_state)) {
      return give_up(Status::PrimalInfeasible, x, true, watch);
    }
    // Per-sample data p = (x, x_t or r, d̂) → the condensed QP's vectors (parametric.hpp).
    if (nd > 0) w.noalias() = dist.Bd * d;
    pvec.head(n) = x;
    pvec.segment(n, ref_vec.size()) = ref_vec;
    pvec.segment(n + ref_vec.size(), nd) = d;
    if (n_window > 0) detail::flatten_window(window, N, pvec.tail(n_window));
    const Status st = solver.solve(pvec, ocp, dense);
    const int target_iterations = result.qp.iterations;
    result.qp = solver.info();
    result.qp.iterations += target_iterations;
    if (st != Status::Optimal) return give_up(st, x, true, watch);
    result.status = st;
    const Vector& z = solver.z();
    result.theta = z.segment(condenser.input_offset(0) + m, par.n_theta());
    result.x_s.noalias() = par.M_x() * result.theta;
    result.u_s.noalias() = par.M_u() * result.theta;
    result.y_s.noalias() = par.N_theta() * result.theta;
    if (nd > 0) {
      result.x_s.noalias() += par.G_x() * d;
      result.u_s.noalias() += par.G_u() * d;
      result.y_s.noalias() += par.N_d() * d;
    }
    double cost = detail::rollout_stage_cost(model, condenser, z, x, nd > 0, w, result.x_s,
                                             result.u_s, settings.Q, settings.R, result.x_pred,
                                             result.u_pred, e_tmp, u_tmp);
    if (settings.terminal == TerminalKind::InvariantSet) {
      e_tmp = result.x_pred.col(N) - result.x_s;
      cost += detail::quadratic(settings.P, e_tmp);
    }
    if (n_window > 0) {
      cost += detail::preview_cost(model, dist.Dd, nd > 0, d, result.x_pred, result.u_pred,
                                   result.u_s, window, settings.Q_preview, y_tmp);
    }
    double vo = 0.0;
    switch (settings.offset) {
      case OffsetCost::StateQuadratic:
        e_tmp = result.x_s - result.x_t;
        vo = detail::quadratic(settings.T, e_tmp);
        break;
      case OffsetCost::OutputQuadratic:
        y_tmp = result.y_s - r;
        vo = detail::quadratic(settings.Q_s, y_tmp) + detail::quadratic(settings.R_s, result.u_s);
        break;
      case OffsetCost::StateOneNorm:
      case OffsetCost::StateInfNorm: {
        // The minimised objective: α·Σt + ρ‖t‖² with t = |x_s − x_t| (or its max).
        const Vector& tz = z;
        const Index t0 = condenser.input_offset(ke) + layout[static_cast<std::size_t>(ke)].t -
                         layout[static_cast<std::size_t>(ke)].nx;
        const double rho = settings.epigraph_regularisation * settings.alpha;
        for (Index i = 0; i < ne; ++i) {
          vo += settings.alpha * tz(t0 + i) + rho * tz(t0 + i) * tz(t0 + i);
        }
        break;
      }
    }
    if (theta_reg > 0.0) vo += theta_reg * result.theta.squaredNorm();
    result.offset_cost = vo;
    result.cost = cost + vo;
    plan.store(result);
    result.solve_time_us = watch.elapsed_us();
    return result;
  }

  Vector d_or_zero(const Vector& d) const { return detail::disturbance_or_zero(d, zero_d); }

  // {(x, θ)}: the terminal region in (x, θ) at d̂ (Γ's slice, or the steady states for the
  // equality variant), as rows over (x, θ).
  sets::Polyhedron terminal_region(const Vector& d) const {
    const SteadyStateParametrisation& par = target.parametrisation();
    const Index n = model.n(), nt = par.n_theta(), nd = par.n_d();
    if (settings.terminal == TerminalKind::InvariantSet) {
      Matrix F(inv->g.size(), n + nt);
      F << inv->F_x, inv->F_theta;
      Vector g = inv->g;
      if (nd > 0) g -= inv->F_d * d;
      return sets::Polyhedron(F, g);
    }
    Matrix Hl;
    Vector hl;
    Zl.stacked(Hl, hl);
    Matrix F = Matrix::Zero(Hl.rows(), n + nt);
    F.rightCols(nt) = Hl * par.M_theta();
    Vector g = hl - Hl * par.G_d() * d;
    Matrix Eq(n, n + nt);
    Eq << Matrix::Identity(n, n), -par.M_x();
    return sets::Polyhedron(F, g, Eq, par.G_x() * d);
  }

  sets::Polyhedron feasible_set_lifted(const Vector& d_in) const {
    const Vector d = d_or_zero(d_in);
    const SteadyStateParametrisation& par = target.parametrisation();
    const Index n = model.n(), m = model.m(), N = settings.horizon, nt = par.n_theta();
    Vector wv = Vector::Zero(n);
    if (par.n_d() > 0) wv = dist.Bd * d;
    Matrix Phi, Gam;
    Vector c;
    detail::LiftedRows rows = detail::stage_rows(model, Z, N, wv, nt, Phi, Gam, c);
    const Index nv = n + N * m + nt;
    // (x(N), θ) as an affine map of v = (x, U, θ).
    Matrix Mw = Matrix::Zero(n + nt, nv);
    Mw.topLeftCorner(n, n) = Phi;
    Mw.block(0, n, n, N * m) = Gam;
    Mw.bottomRightCorner(nt, nt).setIdentity();
    Vector tw = Vector::Zero(n + nt);
    tw.head(n) = c;
    const sets::Polyhedron term = terminal_region(d).affine_preimage(Mw, tw);
    rows.append(term.H(), term.h());
    if (term.num_equalities() > 0) rows.append_eq(term.H_eq(), term.h_eq());
    return sets::Polyhedron(rows.G, rows.h, rows.G_eq, rows.h_eq);
  }

  model::LinearModel model;
  Constraints Z, Zl;
  MpcForTrackingSettings settings;
  estimation::DisturbanceModel dist;
  SteadyStateTarget target;
  std::shared_ptr<const InvariantSetForTracking> inv;
  Index ne = 0, ke = 0, n_term = 0, term_row = 0, epi_row = 0;
  Index n_window = 0;  ///< p·(N+1) with preview, else 0
  double theta_reg = 0.0;
  std::vector<StageLayout> layout;
  std::vector<Matrix> lin_d, lin_pre;
  Matrix lin_ref, Gd_rows;
  Vector lam_lb, lam_ub;
  qp::OcpQp ocp;
  qp::Condenser condenser;
  qp::DenseQp dense;
  detail::QpBackend solver;
  Vector pvec;
  MpcForTrackingResult result;
  detail::PlanMemory plan;
  Vector ref_vec, zero_d, w, e_tmp, u_tmp, y_tmp, xt_shift, shift_l, empty;
  Matrix empty_window;
  std::vector<Vector> lin_buf, base_r;
};

MpcForTracking::MpcForTracking(const model::LinearModel& model, const Constraints& constraints,
                               const MpcForTrackingSettings& settings,
                               const estimation::DisturbanceModel& disturbance)
    : impl_(std::make_unique<Impl>(model, constraints, settings, disturbance)) {}
MpcForTracking::~MpcForTracking() = default;
Index MpcForTracking::nx() const noexcept {
  return impl_->model.n();
}
Index MpcForTracking::nu() const noexcept {
  return impl_->model.m();
}
Index MpcForTracking::ny() const noexcept {
  return impl_->model.p();
}
Index MpcForTracking::nd() const noexcept {
  return impl_->dist.nd();
}
MpcForTracking::MpcForTracking(MpcForTracking&&) noexcept = default;
MpcForTracking& MpcForTracking::operator=(MpcForTracking&&) noexcept = default;

const MpcForTrackingResult& MpcForTracking::control(const VectorCRef& x, const MatrixCRef& r,
                                                    const VectorCRef& d_hat) noexcept {
  // A window of the wrong shape (fewer than 1 + preview columns) reaches Impl::control as an
  // empty r (InvalidInput there); extra columns are ignored.
  const Index h = impl_->settings.preview;
  if (r.cols() < 1 + h || r.rows() != impl_->model.p())
    return impl_->control(x, impl_->empty, impl_->empty_window, impl_->zero_d);
  if (d_hat.size() == 0) return impl_->control(x, r.col(h), r.leftCols(1 + h), impl_->zero_d);
  return impl_->control(x, r.col(h), r.leftCols(1 + h), d_hat);
}

Index MpcForTracking::preview() const noexcept {
  return impl_->settings.preview;
}

const MpcForTrackingResult& MpcForTracking::result() const noexcept {
  return impl_->result;
}
void MpcForTracking::reset() noexcept {
  impl_->plan.clear();
  impl_->solver.reset_warm_start();
}

sets::Polyhedron MpcForTracking::feasible_set_lifted(const Vector& d_hat) const {
  return impl_->feasible_set_lifted(d_hat);
}

namespace {
void check_pair(Index i, Index j, Index n) {
  if (i < 0 || i >= n || j < 0 || j >= n || i == j) {
    throw InvalidArgument("(i, j)",
                          "expected two different state indices in [0, " + std::to_string(n) + ")");
  }
}
}  // namespace

sets::Polygon MpcForTracking::feasible_set(Index i, Index j, const Vector& d_hat) const {
  check_pair(i, j, impl_->model.n());
  return impl_->feasible_set_lifted(d_hat).project_2d(i, j);
}

sets::Polygon MpcForTracking::terminal_projection(Index i, Index j, const Vector& d_hat) const {
  check_pair(i, j, impl_->model.n());
  return impl_->terminal_region(impl_->d_or_zero(d_hat)).project_2d(i, j);
}

sets::Polygon MpcForTracking::steady_state_projection(Index i, Index j) const {
  check_pair(i, j, impl_->model.n());
  const SteadyStateParametrisation& par = impl_->target.parametrisation();
  const Index n = impl_->model.n(), nt = par.n_theta();
  Matrix Hl;
  Vector hl;
  impl_->Zl.stacked(Hl, hl);
  Matrix F = Matrix::Zero(Hl.rows(), n + nt);
  F.rightCols(nt) = Hl * par.M_theta();
  Matrix Eq(n, n + nt);
  Eq << Matrix::Identity(n, n), -par.M_x();
  return sets::Polyhedron(F, hl, Eq, Vector::Zero(n)).project_2d(i, j);
}

bool MpcForTracking::is_feasible(const Vector& x, const Vector& d_hat) const {
  const Index n = impl_->model.n();
  check_size(x, n, "x");
  check_finite(x, "x");
  return detail::has_completion(impl_->feasible_set_lifted(d_hat), x);
}

Index MpcForTracking::horizon() const noexcept {
  return impl_->settings.horizon;
}
const Matrix& MpcForTracking::K() const noexcept {
  return impl_->settings.K;
}
const Matrix& MpcForTracking::P() const noexcept {
  return impl_->settings.P;
}
const MpcForTrackingSettings& MpcForTracking::settings() const noexcept {
  return impl_->settings;
}
const model::LinearModel& MpcForTracking::model() const noexcept {
  return impl_->model;
}
const Constraints& MpcForTracking::constraints() const noexcept {
  return impl_->Z;
}
const SteadyStateParametrisation& MpcForTracking::parametrisation() const noexcept {
  return impl_->target.parametrisation();
}
SteadyStateTarget& MpcForTracking::target() noexcept {
  return impl_->target;
}
std::shared_ptr<const InvariantSetForTracking> MpcForTracking::shared_invariant_set()
    const noexcept {
  return impl_->inv;
}
const InvariantSetForTracking& MpcForTracking::invariant_set() const {
  if (!impl_->inv) {
    throw InvalidArgument("invariant_set", "only TerminalKind::InvariantSet computes Γ");
  }
  return *impl_->inv;
}
Index MpcForTracking::qp_variables() const noexcept {
  return impl_->dense.nz();
}
qp::Condensing MpcForTracking::condensing() const noexcept {
  return impl_->solver.condensing();
}
qp::Backend MpcForTracking::backend() const noexcept {
  return impl_->solver.kind();
}
QpCoordinates MpcForTracking::qp_coordinates() const noexcept {
  return impl_->solver.coordinates();
}
Index MpcForTracking::qp_constraints() const noexcept {
  return impl_->solver.solved_rows(impl_->dense);
}

qp::ParametricQp MpcForTracking::parametric_qp(const Vector& p_min, const Vector& p_max) const {
  const Impl& im = *impl_;
  if (im.settings.offset != OffsetCost::OutputQuadratic) {
    throw InvalidArgument("settings.offset",
                          "explicit MPC needs the OutputQuadratic offset cost (its parameter is "
                          "(x, r, d_hat); the state offset costs add the target's own QP)");
  }
  if (im.n_window > 0) {
    throw InvalidArgument("settings.preview", "explicit MPC is built without preview");
  }
  if (im.settings.backend != qp::Backend::DenseActiveSet) {
    throw InvalidArgument("settings.backend",
                          "explicit MPC needs the condensed QP (DenseActiveSet)");
  }
  if (im.solver.condensing() != qp::Condensing::Plain) {
    throw InvalidArgument("settings.condensing",
                          std::string("explicit MPC needs the plain condensed QP, but set-up "
                                      "chose ") +
                              qp::to_string(im.solver.condensing()) +
                              " (set condensing to plain; explicit MPC is for short horizons)");
  }
  const Index np = im.pvec.size();
  check_size(p_min, np, "p_min");
  check_size(p_max, np, "p_max");
  return qp::ParametricQp::from_dense(
      im.dense, np,
      [&](const Vector& p, qp::DenseQp& d) {
        if (!im.solver.fill_dense(p, d)) throw InvalidArgument("settings.backend", "not set up");
      },
      p_min, p_max);
}

}  // namespace trackmpc::mpc
