#include "mpc/parametric.hpp"

#include <cmath>

#include "trackmpc/core/progress.hpp"

namespace trackmpc::mpc::detail {

namespace {
// Column of the affine map; rows whose bound is infinite keep a zero coefficient.
void column(const Vector& base, const Vector& probe, VectorRef out) {
  for (Index i = 0; i < base.size(); ++i) {
    out(i) = std::isfinite(base(i)) ? probe(i) - base(i) : 0.0;
  }
}

// Every per-sample vector of an OcpQp, in a fixed order: x0, then b, q, r, the bounds per stage.
constexpr std::vector<Vector> qp::OcpQp::*kFields[] = {
    &qp::OcpQp::b,    &qp::OcpQp::q,    &qp::OcpQp::r,    &qp::OcpQp::x_lb, &qp::OcpQp::x_ub,
    &qp::OcpQp::u_lb, &qp::OcpQp::u_ub, &qp::OcpQp::g_lb, &qp::OcpQp::g_ub};

template <class Visit>
void for_each_entry(const qp::OcpQp& ocp, Visit visit) {
  for (Index i = 0; i < ocp.x0.size(); ++i) visit(nullptr, 0, i, ocp.x0(i));
  for (auto field : kFields) {
    const std::vector<Vector>& vs = ocp.*field;
    for (std::size_t k = 0; k < vs.size(); ++k) {
      for (Index i = 0; i < vs[k].size(); ++i) visit(field, k, i, vs[k](i));
    }
  }
}

Vector flatten(const qp::OcpQp& ocp) {
  Index n = 0;
  for_each_entry(ocp, [&](auto, std::size_t, Index, double) { ++n; });
  Vector out(n);
  n = 0;
  for_each_entry(ocp, [&](auto, std::size_t, Index, double v) { out(n++) = v; });
  return out;
}
}  // namespace

void CompactMap::build(const Matrix& full) {
  n_p_ = full.cols();
  cols_.clear();
  for (Index j = 0; j < full.cols(); ++j) {
    if ((full.col(j).array() != 0.0).any()) cols_.push_back(j);
  }
  all_ = static_cast<Index>(cols_.size()) == full.cols();
  if (all_) {
    M_ = full;
    gathered_.resize(0);
    return;
  }
  M_.resize(full.rows(), static_cast<Index>(cols_.size()));
  for (std::size_t j = 0; j < cols_.size(); ++j) M_.col(static_cast<Index>(j)) = full.col(cols_[j]);
  gathered_ = Vector::Zero(M_.cols());
}

void ParametricUpdate::build(qp::OcpQp& ocp, qp::Condenser& condenser, qp::DenseQp& dense,
                             Index n_p, const std::function<void(const Vector&)>& fill) {
  Vector p = Vector::Zero(n_p);
  fill(p);
  condenser.update(ocp, dense);
  g0_ = dense.g;
  lb0_ = dense.c_lb;
  ub0_ = dense.c_ub;
  Matrix Gg = Matrix::Zero(g0_.size(), n_p);
  Matrix Gl = Matrix::Zero(lb0_.size(), n_p);
  Matrix Gu = Matrix::Zero(ub0_.size(), n_p);
  for (Index i = 0; i < n_p; ++i) {
    if (progress_enabled()) {
      report_progress("the QP data's map from the parameter: column " + std::to_string(i + 1) +
                      " of " + std::to_string(n_p));
    }
    p.setZero();
    p(i) = 1.0;
    fill(p);
    condenser.update(ocp, dense);
    Gg.col(i) = dense.g - g0_;
    column(lb0_, dense.c_lb, Gl.col(i));
    column(ub0_, dense.c_ub, Gu.col(i));
  }
  Gg_.build(Gg);
  Gl_.build(Gl);
  Gu_.build(Gu);
  p.setZero();
  fill(p);
  condenser.update(ocp, dense);
}

void OcpParametricUpdate::build(qp::OcpQp& ocp, Index n_p,
                                const std::function<void(const Vector&)>& fill) {
  Vector p = Vector::Zero(n_p);
  fill(p);
  const Vector base = flatten(ocp);
  Matrix cols = Matrix::Zero(base.size(), n_p);
  for (Index j = 0; j < n_p; ++j) {
    p.setZero();
    p(j) = 1.0;
    fill(p);
    column(base, flatten(ocp), cols.col(j));
  }
  p.setZero();
  fill(p);
  // Keep the rows of the entries that depend on p.
  entries_.clear();
  std::vector<Index> rows;
  Index flat = 0;
  for_each_entry(ocp, [&](Field field, std::size_t k, Index i, double) {
    if (cols.row(flat).cwiseAbs().maxCoeff() > 0.0) {
      entries_.push_back({field, k, i});
      rows.push_back(flat);
    }
    ++flat;
  });
  const auto n_e = static_cast<Index>(rows.size());
  base_.resize(n_e);
  map_.resize(n_e, n_p);
  for (Index e = 0; e < n_e; ++e) {
    base_(e) = base(rows[static_cast<std::size_t>(e)]);
    map_.row(e) = cols.row(rows[static_cast<std::size_t>(e)]);
  }
  values_ = base_;
}

void OcpParametricUpdate::apply(const VectorCRef& p, qp::OcpQp& ocp) noexcept {
  values_ = base_;
  values_.noalias() += map_ * p;
  for (std::size_t e = 0; e < entries_.size(); ++e) {
    const Entry& en = entries_[e];
    Vector& v = en.field != nullptr ? (ocp.*en.field)[en.stage] : ocp.x0;
    v(en.i) = values_(static_cast<Index>(e));
  }
}

}  // namespace trackmpc::mpc::detail
