#include "trackmpc/mpc/target_lqr.hpp"

#include "mpc/common.hpp"
#include "trackmpc/core/timer.hpp"

namespace trackmpc::mpc {

struct TargetLqr::Impl {
  Impl(const model::LinearModel& mdl, const Constraints& z, const TargetLqrSettings& s,
       const estimation::DisturbanceModel& d)
      : model(mdl),
        Z(z),
        settings(s),
        dist(d),
        target(mdl, z, detail::controller_target_settings(s.target, s.lambda), d) {
    detail::check_horizon_lambda(1, settings.lambda);
    detail::resolve_lqr_weights(model, settings.Q, settings.R, settings.K, P);
    const Index n = model.n(), m = model.m();
    center = Z.center_point();
    const Vector& c = center;
    result.u = Vector::Zero(m);
    result.x_s = c.head(n);
    result.u_s = c.tail(m);
    result.y_s = model.C() * result.x_s + model.D() * result.u_s;
    result.x_pred = Matrix::Zero(n, 1);
    result.u_pred = Matrix::Zero(m, 0);
    zero_d = Vector::Zero(dist.nd());
    e = Vector::Zero(n);
  }

  const TargetLqrResult& control(const VectorCRef& x, const VectorCRef& r,
                                 const VectorCRef& d) noexcept {
    const Stopwatch watch;
    result.qp = qp::QpInfo{};
    result.cost = 0.0;
    const bool x_valid = x.size() == model.n() && x.allFinite();
    const bool data_valid =
        r.size() == model.p() && r.allFinite() && d.size() == dist.nd() && d.allFinite();
    Status st = Status::InvalidInput;
    if (x_valid && data_valid) {
      const TargetResult& tr = target.solve(r, d);
      result.qp.status = tr.status;
      result.qp.iterations = tr.iterations;
      st = tr.status;
      if (tr.status == Status::Optimal) {
        result.x_s = tr.x_s;
        result.u_s = tr.u_s;
        result.y_s = tr.y_s;
        result.cost = tr.cost;
        result.target_admissible = tr.admissible;
      }
    }
    result.status = st;
    if (x_valid) {
      // u = u_s + K(x − x_s), with the last good target when this one failed.
      e = x - result.x_s;
      result.u = result.u_s;
      result.u.noalias() += settings.K * e;
      result.fallback = st == Status::Optimal ? Fallback::None : Fallback::TerminalLaw;
      result.x_pred.col(0) = x;
    } else {
      result.u = result.u_s;
      result.fallback = Fallback::SteadyInput;
    }
    detail::clamp(result.u, Z.u_min, Z.u_max);
    result.solve_time_us = watch.elapsed_us();
    return result;
  }

  model::LinearModel model;
  Constraints Z;
  TargetLqrSettings settings;
  estimation::DisturbanceModel dist;
  SteadyStateTarget target;
  Matrix P;
  TargetLqrResult result;
  Vector zero_d, e, empty, center;
};

TargetLqr::TargetLqr(const model::LinearModel& model, const Constraints& constraints,
                     const TargetLqrSettings& settings,
                     const estimation::DisturbanceModel& disturbance)
    : impl_(std::make_unique<Impl>(model, constraints, settings, disturbance)) {}
TargetLqr::~TargetLqr() = default;
TargetLqr::TargetLqr(TargetLqr&&) noexcept = default;
TargetLqr& TargetLqr::operator=(TargetLqr&&) noexcept = default;

Index TargetLqr::nx() const noexcept {
  return impl_->model.n();
}
Index TargetLqr::nu() const noexcept {
  return impl_->model.m();
}
Index TargetLqr::ny() const noexcept {
  return impl_->model.p();
}
Index TargetLqr::nd() const noexcept {
  return impl_->dist.nd();
}

const TargetLqrResult& TargetLqr::control(const VectorCRef& x, const MatrixCRef& r,
                                          const VectorCRef& d_hat) noexcept {
  if (r.cols() < 1 || r.rows() != impl_->model.p()) {
    return impl_->control(x, impl_->empty, impl_->zero_d);  // InvalidInput: r of size 0
  }
  if (d_hat.size() == 0) return impl_->control(x, r.col(0), impl_->zero_d);
  return impl_->control(x, r.col(0), d_hat);
}
const TargetLqrResult& TargetLqr::result() const noexcept {
  return impl_->result;
}
void TargetLqr::reset() noexcept {
  // Forget the last target: until one is solved again, the fallback steers to the centre of Z.
  const Index n = impl_->model.n();
  const Vector& c = impl_->center;
  impl_->result.x_s = c.head(n);
  impl_->result.u_s = c.tail(impl_->model.m());
  impl_->result.y_s.noalias() = impl_->model.C() * impl_->result.x_s;
  impl_->result.y_s.noalias() += impl_->model.D() * impl_->result.u_s;
}
const Matrix& TargetLqr::K() const noexcept {
  return impl_->settings.K;
}
const Matrix& TargetLqr::P() const noexcept {
  return impl_->P;
}
const TargetLqrSettings& TargetLqr::settings() const noexcept {
  return impl_->settings;
}
SteadyStateTarget& TargetLqr::target() noexcept {
  return impl_->target;
}

}  // namespace trackmpc::mpc
