#include "trackmpc/mpc/target.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

#include "mpc/common.hpp"
#include "mpc/qp_backend.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/timer.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc {

struct SteadyStateTarget::Impl {
  Impl(const model::LinearModel& model, const Constraints& z, const TargetSettings& s,
       const estimation::DisturbanceModel& dist)
      : settings(s), param(model, dist) {
    check_settings(model, z);
    const Matrix H = cost_in_theta();
    const Matrix Crows = constraint_rows(model);
    const Matrix EqRows = exact_target_rows();
    set_up_qps(H, Crows, EqRows);
    allocate_workspaces(model);
  }

  // Defaults and checks of the settings; Z_s = λZ or the custom set (checked ⊆ Z).
  void check_settings(const model::LinearModel& model, const Constraints& z) {
    const Index n = model.n(), m = model.m(), p = model.p();
    z.validate(n, m);
    if (settings.Q_s.size() == 0) settings.Q_s = Matrix::Identity(p, p);
    if (settings.R_s.size() == 0) settings.R_s = Matrix::Identity(m, m);
    check_shape(settings.Q_s, p, p, "settings.Q_s");
    check_shape(settings.R_s, m, m, "settings.R_s");
    check_positive_definite(settings.Q_s, "settings.Q_s");
    check_positive_semidefinite(settings.R_s, "settings.R_s");
    if (!(settings.lambda > 0.0 && settings.lambda <= 1.0)) {
      throw InvalidArgument("settings.lambda",
                            "expected a value in (0, 1], got " + std::to_string(settings.lambda));
    }
    if (!(settings.regularisation >= 0.0) || !std::isfinite(settings.regularisation)) {
      throw InvalidArgument("settings.regularisation", "expected a finite value >= 0");
    }
    if (!(settings.tol_reached > 0.0)) {
      throw InvalidArgument("settings.tol_reached", "expected a value > 0");
    }
    if (settings.require_every_output_reachable && !param.every_output_reachable()) {
      throw InvalidArgument("model", param.reachability_message());
    }
    if (settings.use_custom_set) {
      settings.custom_set.validate(n, m);
      Z_s = settings.custom_set;
      Matrix H1, H2;
      Vector h1, h2;
      Z_s.stacked(H1, h1);
      z.stacked(H2, h2);
      if (!sets::Polyhedron(H1, h1).is_subset_of(sets::Polyhedron(H2, h2), 1e-9)) {
        throw InvalidArgument("settings.custom_set", "Z_s must be a subset of Z");
      }
    } else {
      Z_s = z.scaled(settings.lambda);
    }
  }

  // The Hessian of ℓ_t in θ (with ε‖x_s‖² when ℓ_t alone is not strictly convex) and the maps
  // of the linear term, g = g_r r + g_d d.
  Matrix cost_in_theta() {
    // Cost in θ (theory.md A.1): y_s = N_θθ + N_d d, u_s = M_uθ + G_u d, x_s = M_xθ + G_x d.
    const Matrix& Nt = param.N_theta();
    const Matrix& Mu = param.M_u();
    const Matrix& Mx = param.M_x();
    Matrix H = 2.0 * (Nt.transpose() * settings.Q_s * Nt + Mu.transpose() * settings.R_s * Mu);
    eps = 0.0;
    if (param.n_theta() > 0) {
      Eigen::SelfAdjointEigenSolver<Matrix> es(H);
      const double lmax = std::max(1.0, es.eigenvalues().cwiseAbs().maxCoeff());
      if (es.eigenvalues().minCoeff() <= 1e-10 * lmax)
        eps = std::max(settings.regularisation, 1e-12);
    }
    H += 2.0 * eps * Mx.transpose() * Mx;
    g_r = -2.0 * Nt.transpose() * settings.Q_s;
    g_d = 2.0 * (Nt.transpose() * settings.Q_s * param.N_d() +
                 Mu.transpose() * settings.R_s * param.G_u() + eps * Mx.transpose() * param.G_x());
    return H;
  }

  // Rows of Z_s on θ: the box as two-sided rows on M_θθ, then the general rows; and their
  // d-dependent shift G_d.
  Matrix constraint_rows(const model::LinearModel& model) {
    const Index n = model.n(), m = model.m(), nt = param.n_theta(), nd = param.n_d();
    const Matrix& Mx = param.M_x();
    const Matrix& Mu = param.M_u();
    const Index q = Z_s.n_general();
    n_box = n + m;
    Matrix Crows(n_box + q, nt);
    Crows.topRows(n_box) = param.M_theta();
    if (q > 0) Crows.bottomRows(q) = Z_s.H_x * Mx + Z_s.H_u * Mu;
    lb_box.resize(n_box);
    ub_box.resize(n_box);
    lb_box << Z_s.x_min, Z_s.u_min;
    ub_box << Z_s.x_max, Z_s.u_max;
    Gd_rows = Matrix(n_box + q, nd);
    Gd_rows.topRows(n_box) = param.G_d();
    if (q > 0) Gd_rows.bottomRows(q) = Z_s.H_x * param.G_x() + Z_s.H_u * param.G_u();
    return Crows;
  }

  // Exact-target rows: U₁ᵀN_θθ = U₁ᵀ(r − N_d d) with U₁ a basis of range(N_θ); the part of
  // r − N_d d along the left null space U₂ must vanish for r to be reachable at all.
  Matrix exact_target_rows() {
    const Matrix& Nt = param.N_theta();
    const Index nt = param.n_theta(), p = param.p();
    Eigen::JacobiSVD<Matrix> svd(Nt, Eigen::ComputeFullU);
    Index rank_n = 0;
    if (nt > 0) {
      const auto& sv = svd.singularValues();
      for (Index i = 0; i < sv.size(); ++i) rank_n += sv(i) > 1e-9 * std::max(1.0, sv(0)) ? 1 : 0;
    }
    const Matrix U = p > 0 ? Matrix(svd.matrixU()) : Matrix(0, 0);
    U1 = U.leftCols(rank_n);
    U2 = U.rightCols(p - rank_n);
    return U1.transpose() * Nt;
  }

  // The weighted problem (5) and the exact-target problem (y_s = r, Muske 1997), set up once.
  void set_up_qps(const Matrix& H, const Matrix& Crows, const Matrix& EqRows) {
    const Index nt = param.n_theta(), q = Z_s.n_general(), rank_n = EqRows.rows();
    weighted = qp::DenseQp(nt, 0, n_box + q);
    weighted.H = H;
    weighted.C = Crows;
    weighted.c_lb.setConstant(-qp::kInf);
    weighted.c_ub.setConstant(qp::kInf);
    weighted.z_lb.setConstant(-qp::kInf);
    weighted.z_ub.setConstant(qp::kInf);
    if (q > 0) weighted.c_ub.tail(q) = Z_s.h;
    weighted.c_lb.head(n_box) = lb_box;
    weighted.c_ub.head(n_box) = ub_box;
    weighted.g.setZero();
    weighted_solver.setup(weighted, settings.qp);

    exact = qp::DenseQp(nt, 0, rank_n + n_box + q);
    exact.H = H;
    exact.C.topRows(rank_n) = EqRows;
    exact.C.bottomRows(n_box + q) = Crows;
    exact.c_lb.tail(n_box + q) = weighted.c_lb;
    exact.c_ub.tail(n_box + q) = weighted.c_ub;
    exact.c_lb.head(rank_n).setZero();
    exact.c_ub.head(rank_n).setZero();
    exact.z_lb.setConstant(-qp::kInf);
    exact.z_ub.setConstant(qp::kInf);
    exact.g.setZero();
    if (settings.exact_first) exact_solver.setup(exact, settings.qp);
  }

  void allocate_workspaces(const model::LinearModel& model) {
    const Index n = model.n(), m = model.m(), p = model.p(), nt = param.n_theta(), nd = param.n_d(),
                q = Z_s.n_general();
    h_gen = Z_s.h;
    rhs = Vector::Zero(p);
    shift = Vector::Zero(n_box + q);
    zero_d = Vector::Zero(nd);
    result.x_s = Vector::Zero(n);
    result.u_s = Vector::Zero(m);
    result.y_s = Vector::Zero(p);
    result.theta = Vector::Zero(nt);
    result.status = Status::NotSetUp;
  }

  const TargetResult& solve(const VectorCRef& r, const VectorCRef& d) noexcept {
    Stopwatch watch;
    result.iterations = 0;
    const Index p = param.p(), nd = param.n_d();
    if (r.size() != p || d.size() != nd || !r.allFinite() || !d.allFinite()) {
      result.status = Status::InvalidInput;
      result.admissible = false;
      result.solve_time_us = watch.elapsed_us();
      return result;
    }
    const Index q = Z_s.n_general();
    // Rows shifted by the disturbance part of the steady state (eq. (11a)).
    shift.noalias() = Gd_rows * d;
    rhs = r;
    rhs.noalias() -= param.N_d() * d;
    bool done = false;
    if (settings.exact_first) {
      const double off = U2.cols() > 0 ? (U2.transpose() * rhs).cwiseAbs().maxCoeff() : 0.0;
      if (off <= settings.tol_reached) {
        const Index rn = U1.cols();
        exact.g.noalias() = g_r * r;
        exact.g.noalias() += g_d * d;
        exact.c_lb.head(rn).noalias() = U1.transpose() * rhs;
        exact.c_ub.head(rn) = exact.c_lb.head(rn);
        exact.c_lb.segment(rn, n_box) = lb_box - shift.head(n_box);
        exact.c_ub.segment(rn, n_box) = ub_box - shift.head(n_box);
        if (q > 0) exact.c_ub.tail(q) = h_gen - shift.tail(q);
        const Status st = exact_solver.solve(exact);
        result.iterations += exact_solver.iterations();
        if (st == Status::Optimal) {
          result.theta = exact_solver.z();
          done = true;
          result.status = Status::Optimal;
        }
      }
    }
    if (!done) {
      weighted.g.noalias() = g_r * r;
      weighted.g.noalias() += g_d * d;
      weighted.c_lb.head(n_box) = lb_box - shift.head(n_box);
      weighted.c_ub.head(n_box) = ub_box - shift.head(n_box);
      if (q > 0) weighted.c_ub.tail(q) = h_gen - shift.tail(q);
      const Status st = weighted_solver.solve(weighted);
      result.iterations += weighted_solver.iterations();
      result.status = st;
      if (st == Status::Optimal) result.theta = weighted_solver.z();
    }
    if (result.status == Status::Optimal) {
      result.x_s.noalias() = param.M_x() * result.theta;
      result.x_s.noalias() += param.G_x() * d;
      result.u_s.noalias() = param.M_u() * result.theta;
      result.u_s.noalias() += param.G_u() * d;
      result.y_s.noalias() = param.N_theta() * result.theta;
      result.y_s.noalias() += param.N_d() * d;
      result.admissible = (result.y_s - r).cwiseAbs().maxCoeff() <= settings.tol_reached;
      rhs = result.y_s - r;
      result.cost =
          detail::quadratic(settings.Q_s, rhs) + detail::quadratic(settings.R_s, result.u_s);
    } else {
      result.admissible = false;
    }
    result.solve_time_us = watch.elapsed_us();
    return result;
  }

  TargetSettings settings;
  SteadyStateParametrisation param;
  Constraints Z_s;
  double eps = 0.0;
  Matrix g_r, g_d, Gd_rows, U1, U2;
  Vector lb_box, ub_box, h_gen, rhs, shift, zero_d;
  Index n_box = 0;
  qp::DenseQp weighted, exact;
  detail::DenseBackend weighted_solver, exact_solver;
  TargetResult result;
};

SteadyStateTarget::SteadyStateTarget(const model::LinearModel& model,
                                     const Constraints& constraints, const TargetSettings& settings,
                                     const estimation::DisturbanceModel& disturbance)
    : impl_(std::make_unique<Impl>(model, constraints, settings, disturbance)) {}
SteadyStateTarget::~SteadyStateTarget() = default;
SteadyStateTarget::SteadyStateTarget(SteadyStateTarget&&) noexcept = default;
SteadyStateTarget& SteadyStateTarget::operator=(SteadyStateTarget&&) noexcept = default;

const TargetResult& SteadyStateTarget::solve(const VectorCRef& r) noexcept {
  return impl_->solve(r, impl_->zero_d);
}
const TargetResult& SteadyStateTarget::solve(const VectorCRef& r,
                                             const VectorCRef& d_hat) noexcept {
  return impl_->solve(r, d_hat);
}
const TargetResult& SteadyStateTarget::result() const noexcept {
  return impl_->result;
}
const SteadyStateParametrisation& SteadyStateTarget::parametrisation() const noexcept {
  return impl_->param;
}
const Constraints& SteadyStateTarget::steady_state_set() const noexcept {
  return impl_->Z_s;
}
const TargetSettings& SteadyStateTarget::settings() const noexcept {
  return impl_->settings;
}
const std::string& SteadyStateTarget::reachability_message() const noexcept {
  return impl_->param.reachability_message();
}

}  // namespace trackmpc::mpc
