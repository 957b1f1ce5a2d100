#include "mpc/terminal_coordinates.hpp"

#include <Eigen/LU>
#include <cmath>
#include <limits>

namespace trackmpc::mpc::detail {

namespace {
// Column of an affine map; rows whose bound is infinite keep a zero coefficient.
void map_column(const Vector& base, const Vector& probe, VectorRef out) {
  for (Index i = 0; i < base.size(); ++i) {
    out(i) = std::isfinite(base(i)) ? probe(i) - base(i) : 0.0;
  }
}
}  // namespace

void RowGroupedMap::build(const Matrix& full) {
  groups_.clear();
  std::map<std::vector<Index>, std::size_t> index;
  for (Index i = 0; i < full.rows(); ++i) {
    const double cut = 1e-13 * full.row(i).cwiseAbs().maxCoeff();
    std::vector<Index> cols;
    for (Index j = 0; j < full.cols(); ++j) {
      if (std::abs(full(i, j)) > cut) cols.push_back(j);
    }
    if (cols.empty()) continue;
    auto it = index.find(cols);
    if (it == index.end()) {
      it = index.emplace(cols, groups_.size()).first;
      groups_.emplace_back();
      groups_.back().cols = cols;
    }
    groups_[it->second].rows.push_back(i);
  }
  for (Group& g : groups_) {
    const auto nr = static_cast<Index>(g.rows.size()), nc = static_cast<Index>(g.cols.size());
    g.M.resize(nr, nc);
    for (Index a = 0; a < nr; ++a) {
      for (Index b = 0; b < nc; ++b) {
        g.M(a, b) = full(g.rows[static_cast<std::size_t>(a)], g.cols[static_cast<std::size_t>(b)]);
      }
    }
    g.gathered = Vector::Zero(nc);
    g.product = Vector::Zero(nr);
  }
}

void RowGroupedMap::add_to(const VectorCRef& p, VectorRef out) const noexcept {
  for (const Group& g : groups_) {
    for (std::size_t b = 0; b < g.cols.size(); ++b)
      g.gathered(static_cast<Index>(b)) = p(g.cols[b]);
    g.product.noalias() = g.M * g.gathered;
    for (std::size_t a = 0; a < g.rows.size(); ++a)
      out(g.rows[a]) += g.product(static_cast<Index>(a));
  }
}

Index TerminalCoordinates::band_width_sum(const Matrix& C) {
  Index sum = 0;
  for (Index i = 0; i < C.rows(); ++i) {
    Index b = 0, e = C.cols();
    while (b < e && C(i, b) == 0.0) ++b;
    while (e > b && C(i, e - 1) == 0.0) --e;
    sum += e - b;
  }
  return sum;
}

// Pivoted QR (column pivoting) on Γ_N: at each step the column with the largest part
// orthogonal to the columns taken (Gram–Schmidt, twice), if more than 1e-6 of its norm.
bool TerminalCoordinates::choose_pivots(const Matrix& gamma_N) {
  const Index nN = gamma_N.rows(), nz = gamma_N.cols();
  piv_.clear();
  rest_.clear();
  if (nN == 0 || nz <= nN) return false;
  std::vector<bool> is_piv(static_cast<std::size_t>(nz), false);
  Matrix R = gamma_N;  // residuals of the columns after the ones taken
  Vector norm0(nz);
  for (Index j = 0; j < nz; ++j) norm0(j) = R.col(j).norm();
  for (Index taken = 0; taken < nN; ++taken) {
    Index best = -1;
    double best_r = 0.0;
    for (Index j = 0; j < nz; ++j) {
      if (is_piv[static_cast<std::size_t>(j)]) continue;
      const double r = R.col(j).norm();
      if (r > best_r && r > 1e-6 * norm0(j)) {
        best_r = r;
        best = j;
      }
    }
    if (best < 0) return false;
    is_piv[static_cast<std::size_t>(best)] = true;
    const Vector q = R.col(best) / best_r;
    for (int pass = 0; pass < 2; ++pass) R -= q * (q.transpose() * R);
  }
  for (Index j = 0; j < nz; ++j) {
    (is_piv[static_cast<std::size_t>(j)] ? piv_ : rest_).push_back(j);
  }
  return true;
}

// T, Γ_π⁻¹, S and the transformed H, C and variable bounds.
void TerminalCoordinates::transform_matrices(const qp::DenseQp& dense, const Matrix& gamma_N) {
  const Index nN = gamma_N.rows(), nz = dense.nz();
  const auto nr = static_cast<Index>(rest_.size());
  Matrix Gp(nN, nN), Gr(nN, nr);
  for (Index j = 0; j < nN; ++j) Gp.col(j) = gamma_N.col(piv_[static_cast<std::size_t>(j)]);
  for (Index j = 0; j < nr; ++j) Gr.col(j) = gamma_N.col(rest_[static_cast<std::size_t>(j)]);
  Gp_inv_ = Gp.partialPivLu().inverse();
  // S: unit columns of Γ_π⁻¹S.
  T_piv_ = Matrix::Zero(nN, nr + nN);
  T_piv_.leftCols(nr) = -Gp_inv_ * Gr;
  Vector S(nN);
  for (Index j = 0; j < nN; ++j) {
    S(j) = 1.0 / Gp_inv_.col(j).norm();
    T_piv_.col(nr + j) = S(j) * Gp_inv_.col(j);
  }
  T_ = Matrix::Zero(nz, nr + nN);
  for (Index i = 0; i < nr; ++i) T_(rest_[static_cast<std::size_t>(i)], i) = 1.0;
  for (Index i = 0; i < nN; ++i) T_.row(piv_[static_cast<std::size_t>(i)]) = T_piv_.row(i);
  bounded_piv_.clear();
  for (Index i = 0; i < nN; ++i) {
    const Index j = piv_[static_cast<std::size_t>(i)];
    if (std::isfinite(dense.z_lb(j)) || std::isfinite(dense.z_ub(j))) bounded_piv_.push_back(i);
  }
  const Index nc = dense.n_ineq(), nb = static_cast<Index>(bounded_piv_.size());
  qp_ = qp::DenseQp(nr + nN, 0, nc + nb);
  const Matrix H = T_.transpose() * dense.H * T_;
  qp_.H = 0.5 * (H + H.transpose());
  qp_.C.topRows(nc) = dense.C * T_;
  for (Index k = 0; k < nb; ++k)
    qp_.C.row(nc + k) = T_piv_.row(bounded_piv_[static_cast<std::size_t>(k)]);
  // Rows on x_N alone (C_i = c_iᵀΓ_N: the terminal rows) become exactly [0, c_iᵀS]: C T would
  // leave rounding noise in the kept columns and so a full band.
  for (Index i = 0; i < nc; ++i) {
    Vector c(nN);
    for (Index k = 0; k < nN; ++k) c(k) = dense.C(i, piv_[static_cast<std::size_t>(k)]);
    if (c.isZero(0.0)) continue;
    const Vector ci = Gp_inv_.transpose() * c;  // c_iᵀ = C(i, π) Γ_π⁻¹
    const double scale = dense.C.row(i).cwiseAbs().maxCoeff();
    if (!((dense.C.row(i) - ci.transpose() * gamma_N).cwiseAbs().maxCoeff() <= 1e-12 * scale)) {
      continue;
    }
    qp_.C.row(i).head(nr).setZero();
    qp_.C.row(i).tail(nN) = ci.cwiseProduct(S).transpose();
  }
  const double inf = std::numeric_limits<double>::infinity();
  for (Index i = 0; i < nr; ++i) {
    qp_.z_lb(i) = dense.z_lb(rest_[static_cast<std::size_t>(i)]);
    qp_.z_ub(i) = dense.z_ub(rest_[static_cast<std::size_t>(i)]);
  }
  qp_.z_lb.tail(nN).setConstant(-inf);
  qp_.z_ub.tail(nN).setConstant(inf);
}

void TerminalCoordinates::transform_vectors(const qp::DenseQp& dense, const Vector& xbar_N,
                                            Vector& g, Vector& lb, Vector& ub, Vector& t) const {
  const Index nN = static_cast<Index>(piv_.size()), nc = dense.n_ineq();
  const auto nb = static_cast<Index>(bounded_piv_.size());
  t = -Gp_inv_ * xbar_N;  // t_π
  Vector tf = Vector::Zero(dense.nz());
  for (Index i = 0; i < nN; ++i) tf(piv_[static_cast<std::size_t>(i)]) = t(i);
  g = T_.transpose() * (dense.g + dense.H * tf);
  const Vector ct = dense.C * tf;
  lb.resize(nc + nb);
  ub.resize(nc + nb);
  lb.head(nc) = dense.c_lb - ct;
  ub.head(nc) = dense.c_ub - ct;
  for (Index k = 0; k < nb; ++k) {
    const Index i = bounded_piv_[static_cast<std::size_t>(k)];
    const Index j = piv_[static_cast<std::size_t>(i)];
    lb(nc + k) = dense.z_lb(j) - t(i);
    ub(nc + k) = dense.z_ub(j) - t(i);
  }
}

bool TerminalCoordinates::build(qp::OcpQp& ocp, qp::Condenser& condenser, qp::DenseQp& dense,
                                Index n_p, const std::function<void(const Vector&)>& fill) {
  const Index N = ocp.horizon();
  if (N < 1 || dense.n_eq() > 0) return false;
  const Matrix& gamma_N = condenser.prediction_matrix(N);
  if (!choose_pivots(gamma_N)) return false;
  transform_matrices(dense, gamma_N);
  Vector p = Vector::Zero(n_p);
  fill(p);
  condenser.update(ocp, dense);
  transform_vectors(dense, condenser.free_response(N), g0_, lb0_, ub0_, t0_);
  Matrix Gg(g0_.size(), n_p), Gl(lb0_.size(), n_p), Gu(ub0_.size(), n_p), Gt(t0_.size(), n_p);
  Vector g, lb, ub, t;
  for (Index i = 0; i < n_p; ++i) {
    p.setZero();
    p(i) = 1.0;
    fill(p);
    condenser.update(ocp, dense);
    transform_vectors(dense, condenser.free_response(N), g, lb, ub, t);
    Gg.col(i) = g - g0_;
    map_column(lb0_, lb, Gl.col(i));
    map_column(ub0_, ub, Gu.col(i));
    Gt.col(i) = t - t0_;
  }
  Gg_.build(Gg);
  Gl_.build(Gl);
  Gu_.build(Gu);
  Gt_.build(Gt);
  p.setZero();
  fill(p);
  condenser.update(ocp, dense);
  t_ = t0_;
  apply(p);
  return true;
}

void TerminalCoordinates::apply(const VectorCRef& p) noexcept {
  qp_.g = g0_;
  Gg_.add_to(p, qp_.g);
  qp_.c_lb = lb0_;
  Gl_.add_to(p, qp_.c_lb);
  qp_.c_ub = ub0_;
  Gu_.add_to(p, qp_.c_ub);
  t_ = t0_;
  Gt_.add_to(p, t_);
}

void TerminalCoordinates::recover(const VectorCRef& z_new, VectorRef z) const noexcept {
  const auto nr = static_cast<Index>(rest_.size());
  for (Index i = 0; i < nr; ++i) z(rest_[static_cast<std::size_t>(i)]) = z_new(i);
  for (std::size_t i = 0; i < piv_.size(); ++i) {
    const auto ii = static_cast<Index>(i);
    z(piv_[i]) = T_piv_.row(ii).dot(z_new) + t_(ii);
  }
}

}  // namespace trackmpc::mpc::detail
