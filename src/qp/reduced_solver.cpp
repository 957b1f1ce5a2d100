#include "trackmpc/qp/reduced_solver.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <string>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::qp {

ReducedDenseSolver::ReducedDenseSolver(const DenseQp& qp, const QpSettings& settings) {
  if (qp.nz() == 0) throw InvalidArgument("qp", "expected at least one variable, got nz = 0");
  // Definiteness is proven by the Cholesky factorisation of the reduced Hessian ZᵀHZ (what the
  // reduced QP needs; H itself may be semidefinite), not by an eigendecomposition of H.
  qp.validate_except_definiteness();
  n_ = qp.nz();
  m_eq_ = qp.n_eq();
  m_c_ = qp.n_ineq();
  eq_c_rows_.clear();
  kept_c_rows_.clear();
  for (Index i = 0; i < m_c_; ++i) {
    const bool eq = qp.c_lb(i) == qp.c_ub(i) && std::isfinite(qp.c_lb(i));
    (eq ? eq_c_rows_ : kept_c_rows_).push_back(i);
  }
  n_eq_ = m_eq_ + static_cast<Index>(eq_c_rows_.size());
  n_red_ = n_ - n_eq_;
  if (n_red_ <= 0) {
    throw InvalidArgument("qp", "expected fewer equality rows than variables (" +
                                    std::to_string(n_eq_) + " equality rows, " +
                                    std::to_string(n_) + " variables): nothing left to optimise");
  }
  eliminate(qp);
  rhs_.setZero(n_eq_);
  v_.setZero(2 * n_eq_);
  rb_.setZero(n_eq_);
  solution_.resize(qp);
  if (!load_vectors(qp)) {
    throw InvalidArgument("qp", "the reduced QP's vectors are not valid (non-finite g or b_eq)");
  }
  reduced_solver_ = DenseActiveSetSolver(reduced_, settings);
}

namespace {

// y (+)= A x for a small row-major A (raw loops: no dispatch overhead).
void rows_times(const RowMatrix& A, const double* __restrict x, double* __restrict y,
                bool accumulate) noexcept {
  const Index r = A.rows(), c = A.cols();
  const double* a = A.data();
  for (Index i = 0; i < r; ++i, a += c) {
    double s = accumulate ? y[i] : 0.0;
    for (Index j = 0; j < c; ++j) s += a[j] * x[j];
    y[i] = s;
  }
}

// A column whose part orthogonal to the columns already chosen is below this fraction of its
// norm is not taken into the basis (keeps E_B well conditioned: the columns are chosen one by
// one, each at least this independent of the ones before).
constexpr double kBasisIndependence = 0.25;

}  // namespace

// The basis: the columns of E that appear in the fewest kept C rows first (ties: the later
// column, i.e. the later input or the steady-state parameter, first), each taken if it is
// independent enough of those already taken (Gram-Schmidt in R^{n_eq}). Eliminating variables
// that few inequality rows use keeps the reduced rows as sparse as the original ones: for the MPC
// for tracking these are θ = (x_s, u_s), which no state-bound row involves, so the reduced QP is
// the inputs' QP with θ's bounds as n_eq extra rows. If this greedy choice falls short, the
// columns of a fully pivoted LU are used instead (and its rank decides independence).
void ReducedDenseSolver::choose_basis(const DenseQp& qp, const Matrix& E) {
  basic_.clear();
  free_.clear();
  if (n_eq_ == 0) {
    for (Index j = 0; j < n_; ++j) free_.push_back(j);
    return;
  }
  Eigen::FullPivLU<Matrix> lu(E);
  if (lu.rank() < n_eq_) {
    throw InvalidArgument("qp",
                          "expected linearly independent equality rows (A_eq and the C rows "
                          "with c_lb == c_ub), but their rank is " +
                              std::to_string(lu.rank()) + " of " + std::to_string(n_eq_));
  }
  std::vector<Index> fill(static_cast<std::size_t>(n_), 0), order;
  for (const Index row : kept_c_rows_) {
    for (Index j = 0; j < n_; ++j) fill[static_cast<std::size_t>(j)] += qp.C(row, j) != 0.0;
  }
  for (Index j = n_; j-- > 0;) order.push_back(j);
  std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) {
    return fill[static_cast<std::size_t>(a)] < fill[static_cast<std::size_t>(b)];
  });
  Matrix Q(n_eq_, n_eq_);
  for (const Index j : order) {
    if (static_cast<Index>(basic_.size()) == n_eq_) break;
    const double norm = E.col(j).norm();
    if (!(norm > 0.0)) continue;
    Vector v = E.col(j);
    const Index k = static_cast<Index>(basic_.size());
    for (int pass = 0; pass < 2; ++pass) v -= Q.leftCols(k) * (Q.leftCols(k).transpose() * v);
    if (v.norm() > kBasisIndependence * norm) {
      Q.col(k) = v / v.norm();
      basic_.push_back(j);
    }
  }
  if (static_cast<Index>(basic_.size()) < n_eq_) {
    basic_.clear();
    for (Index j = 0; j < n_eq_; ++j) basic_.push_back(lu.permutationQ().indices()(j));
  }
  std::sort(basic_.begin(), basic_.end());
  std::vector<char> is_basic(static_cast<std::size_t>(n_), 0);
  for (const Index b : basic_) is_basic[static_cast<std::size_t>(b)] = 1;
  for (Index j = 0; j < n_; ++j) {
    if (!is_basic[static_cast<std::size_t>(j)]) free_.push_back(j);
  }
}

void ReducedDenseSolver::eliminate(const DenseQp& qp) {
  Matrix E(n_eq_, n_);
  E.topRows(m_eq_) = qp.A_eq;
  for (std::size_t j = 0; j < eq_c_rows_.size(); ++j) {
    E.row(m_eq_ + static_cast<Index>(j)) = qp.C.row(eq_c_rows_[j]);
  }
  choose_basis(qp, E);
  const Matrix EB = E(Eigen::all, basic_);
  const Matrix Einv = n_eq_ > 0 ? Matrix(EB.partialPivLu().inverse()) : Matrix(0, 0);
  const Matrix M = -Einv * E(Eigen::all, free_);
  const Matrix HBB = qp.H(basic_, basic_);
  Matrix K = qp.H(free_, basic_);
  K.noalias() += M.transpose() * HBB;
  const Index nk = static_cast<Index>(kept_c_rows_.size());
  reduced_ = DenseQp(n_red_, 0, nk + n_eq_);
  Matrix Hr = qp.H(free_, free_);
  Hr.noalias() += K * M;
  Hr.noalias() += M.transpose() * qp.H(basic_, free_);
  reduced_.H = 0.5 * (Hr + Hr.transpose());
  const Matrix Ck = qp.C(kept_c_rows_, Eigen::all);
  const Matrix CB = Ck(Eigen::all, basic_);
  reduced_.C.topRows(nk) = Ck(Eigen::all, free_);
  reduced_.C.topRows(nk).noalias() += CB * M;
  reduced_.C.bottomRows(n_eq_) = M;
  E_ = E;
  Einv_ = Einv;
  M_ = M;
  W_.resize(n_red_, 2 * n_eq_);
  W_.leftCols(n_eq_) = M.transpose();
  W_.rightCols(n_eq_) = K;
  HB_ = qp.H(basic_, Eigen::all);
  HBB_ = HBB;
  CB_ = CB;
}

// The reduced vectors: z0_B = E_B⁻¹b, g_r = g_N + Mᵀg_B + K z0_B, the kept rows' bounds shifted
// by C_B z0_B, the basic variables' bounds as rows of M, the free ones as bounds on y.
bool ReducedDenseSolver::load_vectors(const DenseQp& qp) noexcept {
  if (qp.g.size() != n_ || qp.b_eq.size() != m_eq_ || qp.c_lb.size() != m_c_ ||
      qp.c_ub.size() != m_c_ || qp.z_lb.size() != n_ || qp.z_ub.size() != n_) {
    return false;
  }
  for (Index i = 0; i < m_eq_; ++i) rhs_(i) = qp.b_eq(i);
  for (std::size_t j = 0; j < eq_c_rows_.size(); ++j) {
    const Index row = eq_c_rows_[j];
    if (!(qp.c_lb(row) == qp.c_ub(row))) return false;
    rhs_(m_eq_ + static_cast<Index>(j)) = qp.c_lb(row);
  }
  double* v = v_.data();
  rows_times(Einv_, rhs_.data(), v + n_eq_, false);  // z0_B
  for (Index j = 0; j < n_eq_; ++j) v[j] = qp.g(basic_[static_cast<std::size_t>(j)]);
  for (Index i = 0; i < n_red_; ++i) {
    const Index col = free_[static_cast<std::size_t>(i)];
    reduced_.g(i) = qp.g(col);
    reduced_.z_lb(i) = qp.z_lb(col);
    reduced_.z_ub(i) = qp.z_ub(col);
  }
  rows_times(W_, v, reduced_.g.data(), true);
  const Index nk = static_cast<Index>(kept_c_rows_.size());
  const double* z0 = v + n_eq_;
  const double* cb = CB_.data();
  for (Index i = 0; i < nk; ++i, cb += n_eq_) {
    double shift = 0.0;
    for (Index j = 0; j < n_eq_; ++j) shift += cb[j] * z0[j];
    const Index row = kept_c_rows_[static_cast<std::size_t>(i)];
    reduced_.c_lb(i) = qp.c_lb(row) - shift;
    reduced_.c_ub(i) = qp.c_ub(row) - shift;
  }
  for (Index j = 0; j < n_eq_; ++j) {
    const Index col = basic_[static_cast<std::size_t>(j)];
    reduced_.c_lb(nk + j) = qp.z_lb(col) - z0[j];
    reduced_.c_ub(nk + j) = qp.z_ub(col) - z0[j];
  }
  return true;
}

// z from y, the inequality multipliers moved to their rows, and the equality multipliers from
// the stationarity rows of the basic variables: E_Bᵀy_E = −(Hz + g + C_keptᵀλ + λ_z)_B.
void ReducedDenseSolver::expand(const DenseQp& qp) noexcept {
  const DenseQpSolution& r = reduced_solver_.solution();
  const Index nk = static_cast<Index>(kept_c_rows_.size());
  DenseQpSolution& s = solution_;
  const double* z0 = v_.data() + n_eq_;
  for (Index i = 0; i < n_red_; ++i) {
    const Index col = free_[static_cast<std::size_t>(i)];
    s.z(col) = r.z(i);
    s.lam_z(col) = r.lam_z(i);
  }
  rows_times(M_, r.z.data(), rb_.data(), false);  // M y
  for (Index j = 0; j < n_eq_; ++j) {
    const Index col = basic_[static_cast<std::size_t>(j)];
    s.z(col) = z0[j] + rb_(j);
    s.lam_z(col) = r.lam_c(nk + j);
  }
  for (Index i = 0; i < nk; ++i) s.lam_c(kept_c_rows_[static_cast<std::size_t>(i)]) = r.lam_c(i);
  rows_times(HB_, s.z.data(), rb_.data(), false);
  for (Index j = 0; j < n_eq_; ++j) {
    const Index col = basic_[static_cast<std::size_t>(j)];
    rb_(j) += qp.g(col) + s.lam_z(col);
  }
  const double* cb = CB_.data();
  for (Index i = 0; i < nk; ++i, cb += n_eq_) {
    const double l = r.lam_c(i);
    if (l == 0.0) continue;
    for (Index j = 0; j < n_eq_; ++j) rb_(j) += cb[j] * l;
  }
  // y_E = −E_B⁻ᵀ r_B, column by column of E_B⁻¹ (row-major: row j of E_B⁻¹ scales r_j).
  const Index n_c_eq = static_cast<Index>(eq_c_rows_.size());
  for (Index i = 0; i < m_eq_; ++i) s.y_eq(i) = 0.0;
  for (Index i = 0; i < n_c_eq; ++i) s.lam_c(eq_c_rows_[static_cast<std::size_t>(i)]) = 0.0;
  const double* ei = Einv_.data();
  for (Index j = 0; j < n_eq_; ++j, ei += n_eq_) {
    const double rj = rb_(j);
    for (Index i = 0; i < m_eq_; ++i) s.y_eq(i) -= ei[i] * rj;
    for (Index i = 0; i < n_c_eq; ++i) {
      s.lam_c(eq_c_rows_[static_cast<std::size_t>(i)]) -= ei[m_eq_ + i] * rj;
    }
  }
}

Status ReducedDenseSolver::solve(const DenseQp& qp) noexcept {
  if (n_ == 0) {
    info_ = QpInfo{};
    return Status::NotSetUp;
  }
  if (!load_vectors(qp)) {
    info_ = QpInfo{};
    info_.status = Status::InvalidInput;
    return info_.status;
  }
  const Status status = reduced_solver_.solve(reduced_);
  info_ = reduced_solver_.info();
  // Objective of the full QP: J(z0 + Zy) = J_r(y) + ½ z0_BᵀH_BB z0_B + g_Bᵀz0_B (v_ = (g_B; z0_B)).
  const double* z0 = v_.data() + n_eq_;
  rows_times(HBB_, z0, rb_.data(), false);
  for (Index j = 0; j < n_eq_; ++j) info_.objective += (0.5 * rb_(j) + v_(j)) * z0[j];
  expand(qp);
  // The equality rows hold up to the rounding of z_B = z0_B + M y; report it with the reduced
  // QP's primal residual.
  rows_times(E_, solution_.z.data(), rb_.data(), false);
  for (Index j = 0; j < n_eq_; ++j) {
    info_.primal_residual = std::max(info_.primal_residual, std::abs(rb_(j) - rhs_(j)));
  }
  return status;
}

}  // namespace trackmpc::qp
