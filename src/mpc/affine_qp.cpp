#include "mpc/affine_qp.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

namespace trackmpc::mpc::detail {

void AffineQp::allocate(Index nz, Index np, Index n_eq, Index nc) {
  H = Matrix::Zero(nz, nz);
  Gp = Matrix::Zero(nz, np);
  Aeq = Matrix::Zero(n_eq, nz);
  Beq = Matrix::Zero(n_eq, np);
  Cz = Matrix::Zero(nc, nz);
  Cp = Matrix::Zero(nc, np);
  c_lb0 = Vector::Constant(nc, -qp::kInf);
  c_ub0 = Vector::Constant(nc, qp::kInf);
  z_lb = Vector::Constant(nz, -qp::kInf);
  z_ub = Vector::Constant(nz, qp::kInf);
  c_tmp_ = Vector::Zero(nc);
  n_full_ = nz;
  pos_.resize(static_cast<std::size_t>(nz));
  for (Index i = 0; i < nz; ++i) pos_[static_cast<std::size_t>(i)] = i;
  elim_.clear();
  elim_row_.clear();
  Ee_ = Matrix::Zero(0, nz);
  Fe_ = Matrix::Zero(0, np);
  z_full_ = Vector::Zero(nz);
  ze_tmp_ = Vector::Zero(0);
}

namespace {

// The first columns of A in `order` that are linearly independent of those taken before
// (Gram–Schmidt, twice, residual > 1e-6 of the column's norm), until rank(A) = A.rows() columns
// are taken; fewer if A does not have full row rank.
std::vector<Index> independent_columns(const Matrix& A, const std::vector<Index>& order) {
  const Index r = A.rows();
  Matrix Q(r, r);
  std::vector<Index> taken;
  for (const Index c : order) {
    if (static_cast<Index>(taken.size()) == r) break;
    const Vector a = A.col(c);
    const double norm = a.norm();
    if (!(norm > 0.0)) continue;
    const Index k = static_cast<Index>(taken.size());
    Vector v = a;
    for (int pass = 0; pass < 2; ++pass) v -= Q.leftCols(k) * (Q.leftCols(k).transpose() * v);
    if (!(v.norm() > 1e-6 * norm)) continue;
    Q.col(k) = v / v.norm();
    taken.push_back(c);
  }
  return taken;
}

}  // namespace

bool AffineQp::eliminate_equalities(const std::vector<Index>& order) {
  const Index n_eq = Aeq.rows(), nz = H.cols(), np = Gp.cols(), nc = Cz.rows();
  if (n_eq == 0) return true;
  elim_ = independent_columns(Aeq, order);
  if (static_cast<Index>(elim_.size()) < n_eq) {
    elim_.clear();
    return false;
  }
  const Index nr = nz - n_eq;
  std::vector<Index> free;
  std::vector<bool> is_elim(static_cast<std::size_t>(nz), false);
  for (const Index e : elim_) is_elim[static_cast<std::size_t>(e)] = true;
  Matrix Ae(n_eq, n_eq), Af(n_eq, nr);
  for (Index i = 0; i < nz; ++i) {
    if (is_elim[static_cast<std::size_t>(i)]) continue;
    pos_[static_cast<std::size_t>(i)] = static_cast<Index>(free.size());
    Af.col(static_cast<Index>(free.size())) = Aeq.col(i);
    free.push_back(i);
  }
  for (Index k = 0; k < n_eq; ++k) {
    pos_[static_cast<std::size_t>(elim_[static_cast<std::size_t>(k)])] = -1 - k;
    Ae.col(k) = Aeq.col(elim_[static_cast<std::size_t>(k)]);
  }
  const Eigen::FullPivLU<Matrix> lu(Ae);
  Ee_ = -lu.solve(Af);
  Fe_ = lu.solve(Beq);
  // E and F of z = Eζ + Fp.
  Matrix E = Matrix::Zero(nz, nr), F = Matrix::Zero(nz, np);
  for (Index j = 0; j < nr; ++j) E(free[static_cast<std::size_t>(j)], j) = 1.0;
  for (Index k = 0; k < n_eq; ++k) {
    E.row(elim_[static_cast<std::size_t>(k)]) = Ee_.row(k);
    F.row(elim_[static_cast<std::size_t>(k)]) = Fe_.row(k);
  }
  const Matrix HF = H * F;
  Gp = (E.transpose() * (HF + Gp)).eval();
  H = (E.transpose() * H * E).eval();
  H = 0.5 * (H + H.transpose());
  // Rows: the original ones, then one per eliminated variable with a finite bound.
  elim_row_.assign(static_cast<std::size_t>(n_eq), -1);
  Index extra = 0;
  for (Index k = 0; k < n_eq; ++k) {
    const Index e = elim_[static_cast<std::size_t>(k)];
    if (std::isfinite(z_lb(e)) || std::isfinite(z_ub(e))) {
      elim_row_[static_cast<std::size_t>(k)] = nc + extra++;
    }
  }
  Matrix Cz2(nc + extra, nr), Cp2(nc + extra, np);
  Vector lb2(nc + extra), ub2(nc + extra), zl(nr), zu(nr);
  Cz2.topRows(nc) = Cz * E;
  Cp2.topRows(nc) = Cp + Cz * F;
  lb2.head(nc) = c_lb0;
  ub2.head(nc) = c_ub0;
  for (Index k = 0; k < n_eq; ++k) {
    const Index row = elim_row_[static_cast<std::size_t>(k)];
    if (row < 0) continue;
    const Index e = elim_[static_cast<std::size_t>(k)];
    Cz2.row(row) = Ee_.row(k);
    Cp2.row(row) = Fe_.row(k);
    lb2(row) = z_lb(e);
    ub2(row) = z_ub(e);
  }
  for (Index j = 0; j < nr; ++j) {
    zl(j) = z_lb(free[static_cast<std::size_t>(j)]);
    zu(j) = z_ub(free[static_cast<std::size_t>(j)]);
  }
  Cz = std::move(Cz2);
  Cp = std::move(Cp2);
  c_lb0 = std::move(lb2);
  c_ub0 = std::move(ub2);
  z_lb = std::move(zl);
  z_ub = std::move(zu);
  Aeq = Matrix::Zero(0, nr);
  Beq = Matrix::Zero(0, np);
  c_tmp_ = Vector::Zero(Cz.rows());
  ze_tmp_ = Vector::Zero(n_eq);
  return true;
}

const Vector& AffineQp::expand(const Vector& p) noexcept {
  const Vector& zeta = solver->solution().z;
  for (Index i = 0; i < n_full_; ++i) {
    const Index j = pos_[static_cast<std::size_t>(i)];
    if (j >= 0) z_full_(i) = zeta(j);
  }
  if (elim_.empty()) return z_full_;
  ze_tmp_.noalias() = Ee_ * zeta;
  ze_tmp_.noalias() += Fe_ * p;
  for (std::size_t k = 0; k < elim_.size(); ++k) z_full_(elim_[k]) = ze_tmp_(static_cast<Index>(k));
  return z_full_;
}

double AffineQp::bound_multiplier(const qp::DenseQpSolution& s, Index i) const noexcept {
  const Index j = pos_[static_cast<std::size_t>(i)];
  if (j >= 0) return s.lam_z(j);
  const Index row = elim_row_[static_cast<std::size_t>(-1 - j)];
  return row >= 0 ? s.lam_c(row) : 0.0;
}

void AffineQp::set_bound_multiplier(qp::DenseQpSolution& s, Index i, double y) const noexcept {
  const Index j = pos_[static_cast<std::size_t>(i)];
  if (j >= 0) {
    s.lam_z(j) = y;
    return;
  }
  const Index row = elim_row_[static_cast<std::size_t>(-1 - j)];
  if (row >= 0) s.lam_c(row) = y;
}

void AffineQp::add_cost(const Matrix& Ez, const Matrix& Ep, const Matrix& W) {
  const Matrix WEz = W * Ez;
  H.noalias() += 2.0 * Ez.transpose() * WEz;
  Gp.noalias() += 2.0 * WEz.transpose() * Ep;
}

void AffineQp::set_rows(Index row, const Matrix& Mz, const Matrix& Mp, const Vector& lo,
                        const Vector& hi) {
  Cz.middleRows(row, Mz.rows()) = Mz;
  Cp.middleRows(row, Mp.rows()) = Mp;
  c_lb0.segment(row, lo.size()) = lo;
  c_ub0.segment(row, hi.size()) = hi;
}

void AffineQp::set_equalities(Index row, const Matrix& Mz, const Matrix& Mp) {
  Aeq.middleRows(row, Mz.rows()) = Mz;
  Beq.middleRows(row, Mp.rows()) = -Mp;
}

double AffineQp::condition(double min_reg, double null_space_weight) {
  H = 0.5 * (H + H.transpose());
  if (Aeq.rows() > 0) {
    // ρ‖A_eq z − B_eq p‖² = ρ zᵀA_eqᵀA_eq z − 2ρ (B_eq p)ᵀA_eq z + const.
    const Matrix AAt = Aeq * Aeq.transpose();
    Eigen::SelfAdjointEigenSolver<Matrix> ea(AAt, Eigen::EigenvaluesOnly);
    rho = std::max(1.0, H.diagonal().maxCoeff()) / std::max(1.0, ea.eigenvalues().maxCoeff());
    H.noalias() += 2.0 * rho * Aeq.transpose() * Aeq;
    Gp.noalias() -= 2.0 * rho * Aeq.transpose() * Beq;
  }
  // Directions along which the cost is flat (the QP is not strictly convex there): V_0, the
  // eigenvectors of H with eigenvalues <= 1e-11·λ_max (1e-9 for the null-space variant).
  Eigen::SelfAdjointEigenSolver<Matrix> es(H);
  const double lmax = std::max(1.0, es.eigenvalues().cwiseAbs().maxCoeff());
  const double tol = (null_space_weight > 0.0 ? 1e-9 : 1e-11) * lmax;
  Index k = 0;
  while (k < H.rows() && es.eigenvalues()(k) <= tol) ++k;
  reg = 0.0;
  V0 = Matrix::Zero(H.rows(), 0);
  v0_tmp_ = Vector::Zero(0);
  if (k == 0) return reg;
  if (null_space_weight > 0.0) {
    // reg·‖V_0ᵀz‖²: the other directions stay exact, cond(H) ≈ 1/null_space_weight.
    reg = std::max(min_reg, null_space_weight * lmax);
    V0 = es.eigenvectors().leftCols(k);
    v0_tmp_ = Vector::Zero(k);
    H.noalias() += 2.0 * reg * V0 * V0.transpose();
    H = 0.5 * (H + H.transpose());
  } else {
    // reg·‖z‖² (V_0 = I for regularisation_cost).
    reg = std::max(min_reg, 1e-12 * lmax);
    H.diagonal().array() += 2.0 * reg;
  }
  return reg;
}

double AffineQp::regularisation_cost(const Vector& z) noexcept {
  if (reg == 0.0) return 0.0;
  if (V0.cols() == 0) return reg * z.squaredNorm();
  v0_tmp_.noalias() = V0.transpose() * z;
  return reg * v0_tmp_.squaredNorm();
}

void AffineQp::setup(const qp::QpSettings& settings, bool scale_objective) {
  if (scale_objective) {
    // A power of two: exact, so H and G_p only change exponent.
    const double hmax = H.diagonal().cwiseAbs().maxCoeff();
    if (hmax > 0.0 && std::isfinite(hmax)) {
      objective_scale = std::ldexp(1.0, -static_cast<int>(std::lround(std::log2(hmax))));
      H *= objective_scale;
      Gp *= objective_scale;
    }
  }
  dense = qp::DenseQp(H.rows(), Aeq.rows(), Cz.rows());
  dense.H = H;
  dense.g.setZero();
  dense.A_eq = Aeq;
  dense.b_eq.setZero();
  dense.C = Cz;
  dense.c_lb = c_lb0;
  dense.c_ub = c_ub0;
  dense.z_lb = z_lb;
  dense.z_ub = z_ub;
  solver = std::make_unique<qp::DenseActiveSetSolver>(dense, settings);
  // The columns of C_p that are not zero (the periodic and harmonic MPC's reference window
  // enters the cost only): load() multiplies by those alone.
  cp_cols_.clear();
  for (Index j = 0; j < Cp.cols(); ++j) {
    if (!Cp.col(j).isZero(0.0)) cp_cols_.push_back(j);
  }
  Cp_used_.resize(Cp.rows(), static_cast<Index>(cp_cols_.size()));
  for (std::size_t k = 0; k < cp_cols_.size(); ++k) {
    Cp_used_.col(static_cast<Index>(k)) = Cp.col(cp_cols_[k]);
  }
  p_used_ = Vector::Zero(Cp_used_.cols());
}

void AffineQp::load(const Vector& p) noexcept {
  dense.g.noalias() = Gp * p;
  dense.b_eq.noalias() = Beq * p;
  for (std::size_t k = 0; k < cp_cols_.size(); ++k) p_used_(static_cast<Index>(k)) = p(cp_cols_[k]);
  c_tmp_.noalias() = Cp_used_ * p_used_;
  dense.c_lb = c_lb0 - c_tmp_;
  dense.c_ub = c_ub0 - c_tmp_;
}

sets::Polyhedron AffineQp::lifted_feasible_set(Index nx, const Vector& rest, const Vector& x_min,
                                               const Vector& x_max) const {
  const Index nz = Cz.cols(), np = Cp.cols();
  if (nx < 0 || nx + rest.size() != np) {
    throw DimensionError("rest", "expected " + std::to_string(np - nx) +
                                     " parameter entries, got " + std::to_string(rest.size()));
  }
  const Index nv = nx + nz;
  const Vector shift = Cp.rightCols(np - nx) * rest;  // the fixed part of C_p p
  std::vector<std::pair<Vector, double>> rows;
  auto add = [&](Vector a, double b) {
    if (std::isfinite(b)) rows.emplace_back(std::move(a), b);
  };
  for (Index i = 0; i < Cz.rows(); ++i) {
    Vector a(nv);
    a.head(nx) = Cp.row(i).head(nx).transpose();
    a.tail(nz) = Cz.row(i).transpose();
    add(a, c_ub0(i) - shift(i));  // C_z z + C_px x <= c_ub0 − C_pr rest
    add(-a, -(c_lb0(i) - shift(i)));
  }
  for (Index k = 0; k < nz; ++k) {
    Vector a = Vector::Zero(nv);
    a(nx + k) = 1.0;
    add(a, z_ub(k));
    add(-a, -z_lb(k));
  }
  for (Index k = 0; k < nx; ++k) {
    Vector a = Vector::Zero(nv);
    a(k) = 1.0;
    add(a, x_max(k));
    add(-a, -x_min(k));
  }
  Matrix G(static_cast<Index>(rows.size()), nv);
  Vector g(G.rows());
  for (Index i = 0; i < G.rows(); ++i) {
    G.row(i) = rows[static_cast<std::size_t>(i)].first.transpose();
    g(i) = rows[static_cast<std::size_t>(i)].second;
  }
  // A_eq z = B_eq p  <=>  −B_eq,x x + A_eq z = B_eq,r rest.
  Matrix E(Aeq.rows(), nv);
  E.leftCols(nx) = -Beq.leftCols(nx);
  E.rightCols(nz) = Aeq;
  const Vector e = Beq.rightCols(np - nx) * rest;
  return sets::Polyhedron(G, g, E, e);
}

sets::Polyhedron artificial_feasible_set(const AffineQp& qp, Index n, Index nd, const Vector& d_hat,
                                         const Constraints& Z) {
  if (d_hat.size() != 0 && d_hat.size() != nd) {
    throw DimensionError("d_hat", "expected " + std::to_string(nd) + " entries or none, got " +
                                      std::to_string(d_hat.size()));
  }
  check_finite(d_hat, "d_hat");
  Vector rest = Vector::Zero(qp.Cp.cols() - n);
  if (d_hat.size() == nd && nd > 0) rest.tail(nd) = d_hat;
  return qp.lifted_feasible_set(n, rest, Z.x_min, Z.x_max);
}

void check_state_pair(Index i, Index j, Index n) {
  if (i < 0 || i >= n || j < 0 || j >= n || i == j) {
    throw InvalidArgument("(i, j)",
                          "expected two different state indices in [0, " + std::to_string(n) + ")");
  }
}

}  // namespace trackmpc::mpc::detail
