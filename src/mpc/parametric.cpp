#include "mpc/parametric.hpp"

#include <cmath>

namespace trackmpc::mpc::detail {

namespace {
// Column of the affine map; rows whose bound is infinite keep a zero coefficient.
void column(const Vector& base, const Vector& probe, VectorRef out) {
  for (Index i = 0; i < base.size(); ++i) {
    out(i) = std::isfinite(base(i)) ? probe(i) - base(i) : 0.0;
  }
}
}  // namespace

void ParametricUpdate::build(qp::OcpQp& ocp, qp::Condenser& condenser, qp::DenseQp& dense,
                             Index n_p, const std::function<void(const Vector&)>& fill) {
  Vector p = Vector::Zero(n_p);
  fill(p);
  condenser.update(ocp, dense);
  g0_ = dense.g;
  lb0_ = dense.c_lb;
  ub0_ = dense.c_ub;
  Gg_ = Matrix::Zero(g0_.size(), n_p);
  Gl_ = Matrix::Zero(lb0_.size(), n_p);
  Gu_ = Matrix::Zero(ub0_.size(), n_p);
  for (Index i = 0; i < n_p; ++i) {
    p.setZero();
    p(i) = 1.0;
    fill(p);
    condenser.update(ocp, dense);
    Gg_.col(i) = dense.g - g0_;
    column(lb0_, dense.c_lb, Gl_.col(i));
    column(ub0_, dense.c_ub, Gu_.col(i));
  }
  p.setZero();
  fill(p);
  condenser.update(ocp, dense);
}

}  // namespace trackmpc::mpc::detail
