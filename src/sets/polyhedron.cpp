// Polyhedron: construction, affine maps, LP-based queries and redundancy removal.
#include "trackmpc/sets/polyhedron.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "sets_detail.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/progress.hpp"
#include "trackmpc/sets/lp_solver.hpp"

namespace trackmpc::sets {

namespace detail {

LpSolver make_lp(const Polyhedron& P) {
  LpSolver lp;
  lp.load(P.H(), P.h(), P.H_eq(), P.h_eq());
  return lp;
}

[[noreturn]] void throw_lp_error(const std::string& where, LpStatus status) {
  throw NumericalError(where + ": the LP solver failed (status " + to_string(status) + ")");
}

Polyhedron canonical_empty(Index dim) {
  if (dim == 0) return Polyhedron(Matrix::Zero(1, 0), Vector::Constant(1, -1.0));
  Matrix H = Matrix::Zero(2, dim);
  H(0, 0) = 1;
  H(1, 0) = -1;
  return Polyhedron(H, Vector::Constant(2, -1.0));
}

}  // namespace detail

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Number of columns from an (H, H_eq) pair where a 0x0 matrix means "none".
Index columns_of(MatrixCRef H, MatrixCRef H_eq) {
  if (H.rows() == 0 && H.cols() == 0) return H_eq.cols();
  return H.cols();
}

void check_index(Index i, Index dim, const std::string& name) {
  if (i < 0 || i >= dim) {
    throw InvalidArgument(name, "expected a coordinate index in [0, " + std::to_string(dim) +
                                    "), got " + std::to_string(i));
  }
}

// Rows normalised to unit norm, zero rows (|row| <= 1e-14) dropped; `zero_ok` receives false if
// a dropped zero row had a right-hand side below -tol (for equalities: |rhs| > tol).
void normalise_rows(const Matrix& H, const Vector& h, bool equality, double tol, Matrix& Hn,
                    Vector& hn, bool& zero_ok) {
  std::vector<Index> keep;
  Vector norms(H.rows());
  zero_ok = true;
  for (Index i = 0; i < H.rows(); ++i) {
    norms(i) = H.row(i).norm();
    if (norms(i) <= 1e-14) {
      if (equality ? std::abs(h(i)) > tol : h(i) < -tol) zero_ok = false;
    } else {
      keep.push_back(i);
    }
  }
  Hn.resize(static_cast<Index>(keep.size()), H.cols());
  hn.resize(static_cast<Index>(keep.size()));
  for (size_t k = 0; k < keep.size(); ++k) {
    const Index i = keep[k];
    Hn.row(static_cast<Index>(k)) = H.row(i) / norms(i);
    hn(static_cast<Index>(k)) = h(i) / norms(i);
  }
}

}  // namespace

Polyhedron::Polyhedron(MatrixCRef H, VectorCRef h) : Polyhedron(H, h, Matrix(), Vector()) {}

Polyhedron::Polyhedron(MatrixCRef H, VectorCRef h, MatrixCRef H_eq, VectorCRef h_eq) {
  const Index n = columns_of(H, H_eq);
  if (H.rows() > 0 || H.cols() > 0) check_shape(H, H.rows(), n, "H");
  if (H_eq.rows() > 0) check_shape(H_eq, H_eq.rows(), n, "H_eq");
  check_size(h, H.rows(), "h");
  check_size(h_eq, H_eq.rows(), "h_eq");
  check_finite(H, "H");
  check_finite(h, "h");
  check_finite(H_eq, "H_eq");
  check_finite(h_eq, "h_eq");
  dim_ = n;
  H_ = H;
  h_ = h;
  H_eq_ = H_eq.rows() > 0 ? Matrix(H_eq) : Matrix(0, n);
  h_eq_ = h_eq;
  if (H_.rows() == 0) H_.resize(0, n);
}

Polyhedron Polyhedron::universe(Index dim) {
  if (dim < 0) throw InvalidArgument("dim", "expected a non-negative dimension");
  return Polyhedron(Matrix(0, dim), Vector(0));
}

Polyhedron Polyhedron::box(VectorCRef lower, VectorCRef upper) {
  check_size(upper, lower.size(), "upper");
  check_bounds(lower, upper, "lower/upper");
  const Index n = lower.size();
  Matrix H(2 * n, n);
  Vector h(2 * n);
  Index m = 0;
  for (Index i = 0; i < n; ++i) {
    if (std::isfinite(upper(i))) {
      H.row(m).setZero();
      H(m, i) = 1;
      h(m++) = upper(i);
    } else if (upper(i) == -kInf) {
      throw InvalidArgument("upper", "expected entries > -inf");
    }
    if (std::isfinite(lower(i))) {
      H.row(m).setZero();
      H(m, i) = -1;
      h(m++) = -lower(i);
    } else if (lower(i) == kInf) {
      throw InvalidArgument("lower", "expected entries < +inf");
    }
  }
  return Polyhedron(H.topRows(m), h.head(m));
}

Polyhedron Polyhedron::cartesian_product(const Polyhedron& P1, const Polyhedron& P2) {
  const Index n1 = P1.dim(), n2 = P2.dim();
  Matrix H = Matrix::Zero(P1.num_constraints() + P2.num_constraints(), n1 + n2);
  H.topLeftCorner(P1.num_constraints(), n1) = P1.H();
  H.bottomRightCorner(P2.num_constraints(), n2) = P2.H();
  Vector h(H.rows());
  h << P1.h(), P2.h();
  Matrix E = Matrix::Zero(P1.num_equalities() + P2.num_equalities(), n1 + n2);
  E.topLeftCorner(P1.num_equalities(), n1) = P1.H_eq();
  E.bottomRightCorner(P2.num_equalities(), n2) = P2.H_eq();
  Vector e(E.rows());
  e << P1.h_eq(), P2.h_eq();
  return Polyhedron(H, h, E, e);
}

Polyhedron Polyhedron::intersect(const Polyhedron& other) const {
  if (other.dim() != dim_) {
    throw DimensionError("other", "expected a polyhedron of dimension " + std::to_string(dim_) +
                                      ", got dimension " + std::to_string(other.dim()));
  }
  Matrix H(num_constraints() + other.num_constraints(), dim_);
  H << H_, other.H();
  Vector h(H.rows());
  h << h_, other.h();
  Matrix E(num_equalities() + other.num_equalities(), dim_);
  E << H_eq_, other.H_eq();
  Vector e(E.rows());
  e << h_eq_, other.h_eq();
  return Polyhedron(H, h, E, e);
}

Polyhedron Polyhedron::affine_preimage(MatrixCRef M, VectorCRef t) const {
  if (M.rows() != dim_) {
    throw DimensionError("M", "expected " + std::to_string(dim_) +
                                  " rows (the dimension of P), got " +
                                  shape_string(M.rows(), M.cols()));
  }
  check_finite(M, "M");
  check_size(t, dim_, "t");
  check_finite(t, "t");
  // H (M x + t) <= h  <=>  (H M) x <= h − H t.
  return Polyhedron(H_ * M, h_ - H_ * t, H_eq_ * M, h_eq_ - H_eq_ * t);
}

Polyhedron Polyhedron::affine_image(MatrixCRef M, VectorCRef t) const {
  check_shape(M, dim_, dim_, "M");
  check_finite(M, "M");
  check_size(t, dim_, "t");
  check_finite(t, "t");
  if (dim_ > 0) {
    Eigen::JacobiSVD<Matrix> svd(M);
    const Vector s = svd.singularValues();
    if (!(s(dim_ - 1) > 1e-12 * s(0))) {
      std::ostringstream os;
      os << "expected an invertible matrix (reciprocal condition number >= 1e-12), got singular "
            "values from "
         << s(0) << " down to " << s(dim_ - 1)
         << "; the image under a singular map is a projection: use project_2d() or project()";
      throw InvalidArgument("M", os.str());
    }
  }
  // y = M x + t  <=>  x = M⁻¹(y − t):  H M⁻¹ y <= h + H M⁻¹ t.
  const Matrix Minv = M.fullPivLu().inverse();
  const Matrix G = H_ * Minv;
  const Matrix G_eq = H_eq_ * Minv;
  return Polyhedron(G, h_ + G * t, G_eq, h_eq_ + G_eq * t);
}

Polyhedron Polyhedron::translate(VectorCRef t) const {
  check_size(t, dim_, "t");
  check_finite(t, "t");
  return Polyhedron(H_, h_ + H_ * t, H_eq_, h_eq_ + H_eq_ * t);
}

Polyhedron Polyhedron::scale(double lambda, VectorCRef center) const {
  if (!(lambda > 0) || !std::isfinite(lambda)) {
    std::ostringstream os;
    os << "expected a positive finite factor, got " << lambda;
    throw InvalidArgument("lambda", os.str());
  }
  check_size(center, dim_, "center");
  check_finite(center, "center");
  // y = c + λ(x − c):  H x <= h  <=>  H y <= λ h + (1 − λ) H c.
  return Polyhedron(H_, lambda * h_ + (1 - lambda) * (H_ * center), H_eq_,
                    lambda * h_eq_ + (1 - lambda) * (H_eq_ * center));
}

Polyhedron Polyhedron::scale(double lambda) const {
  return scale(lambda, Vector::Zero(dim_));
}

bool Polyhedron::contains(VectorCRef x, double tol) const {
  check_size(x, dim_, "x");
  check_finite(x, "x");
  if (!(tol >= 0)) throw InvalidArgument("tol", "expected a non-negative tolerance");
  if (H_.rows() > 0 && ((H_ * x - h_).array() > tol).any()) return false;
  if (H_eq_.rows() > 0 && ((H_eq_ * x - h_eq_).array().abs() > tol).any()) return false;
  return true;
}

namespace {

// The least normalised violation s* = min { s : H x − s·‖H_i‖₂ <= h, H_eq x = h_eq, s >= −1 }:
// an LP that is feasible (for consistent equalities) and bounded whatever P is, which Clp
// solves where the plain feasibility problem of a set that is empty or nonempty by a hair
// (|s*| ~ 1e-7) ends in a status error (issue 16: MpcForTracking::is_feasible on a state
// 3.4e-7 outside X_N).
LpResult least_violation(const Polyhedron& P) {
  const Index n = P.dim(), m = P.H().rows();
  Matrix H(m, n + 1);
  H.leftCols(n) = P.H();
  H.col(n) = -P.H().rowwise().norm();
  Matrix H_eq = Matrix::Zero(P.H_eq().rows(), n + 1);
  H_eq.leftCols(n) = P.H_eq();
  Vector lb = Vector::Constant(n + 1, -std::numeric_limits<double>::infinity());
  lb(n) = -1.0;
  Vector c = Vector::Zero(n + 1);
  c(n) = 1.0;
  LpSolver lp;
  return lp.solve(c, H, P.h(), H_eq, P.h_eq(), lb, Vector());
}

}  // namespace

bool Polyhedron::is_empty() const {
  LpSolver lp = detail::make_lp(*this);
  const LpResult r = lp.minimize(Vector::Zero(dim_));
  if (r.status == LpStatus::Infeasible) return true;
  if (r.status == LpStatus::Optimal) return false;
  // Clp gave up on the feasibility problem: decide by the least violation instead, with the
  // same tolerance as Clp's feasibility test.
  const LpResult v = least_violation(*this);
  if (v.status == LpStatus::Infeasible) return true;  // inconsistent equalities
  if (v.status == LpStatus::Optimal) return v.objective > LpSettings{}.primal_tolerance;
  detail::throw_lp_error("Polyhedron::is_empty", r.status);
  return false;
}

bool Polyhedron::is_bounded() const {
  LpSolver lp = detail::make_lp(*this);
  for (Index i = 0; i < dim_; ++i) {
    for (double sign : {1.0, -1.0}) {
      const LpResult r = lp.maximize(sign * Vector::Unit(dim_, i));
      if (r.status == LpStatus::Infeasible) return true;
      if (r.status == LpStatus::Unbounded) return false;
      if (r.status != LpStatus::Optimal) detail::throw_lp_error("Polyhedron::is_bounded", r.status);
    }
  }
  return true;
}

ChebyshevBall Polyhedron::chebyshev_center() const {
  // max r  s.t.  H_i x + ‖N H_iᵀ‖ r <= h_i,  H_eq x = h_eq,  r >= 0, where N projects onto the
  // null space of H_eq so that the ball lives in the affine hull of the equalities.
  const Index m = num_constraints(), n = dim_;
  Matrix N = Matrix::Identity(n, n);
  if (num_equalities() > 0) {
    Eigen::JacobiSVD<Matrix> svd(H_eq_, Eigen::ComputeFullV);
    const double smax = svd.singularValues().size() > 0 ? svd.singularValues()(0) : 0.0;
    Index rank = 0;
    for (Index k = 0; k < svd.singularValues().size(); ++k) {
      if (svd.singularValues()(k) > 1e-12 * std::max(1.0, smax)) ++rank;
    }
    const Matrix V = svd.matrixV().rightCols(n - rank);
    N = V * V.transpose();
  }
  Matrix A(m, n + 1);
  A.leftCols(n) = H_;
  for (Index i = 0; i < m; ++i) A(i, n) = (N * H_.row(i).transpose()).norm();
  Matrix E = Matrix::Zero(num_equalities(), n + 1);
  E.leftCols(n) = H_eq_;
  Vector lb = Vector::Constant(n + 1, -kInf);
  lb(n) = 0;
  LpSolver lp;
  lp.load(A, h_, E, h_eq_, lb, Vector::Constant(n + 1, kInf));
  const LpResult r = lp.maximize(Vector::Unit(n + 1, n));
  ChebyshevBall ball;
  if (r.status == LpStatus::Infeasible) {
    throw InfeasibleError("Polyhedron::chebyshev_center: the polyhedron is empty");
  }
  if (r.status == LpStatus::Unbounded) {
    // Arbitrarily large balls fit: report any feasible point as the centre.
    LpSolver feas = detail::make_lp(*this);
    const LpResult f = feas.minimize(Vector::Zero(n));
    if (f.status != LpStatus::Optimal)
      detail::throw_lp_error("Polyhedron::chebyshev_center", f.status);
    ball.center = f.x;
    ball.radius = kInf;
    return ball;
  }
  if (r.status != LpStatus::Optimal)
    detail::throw_lp_error("Polyhedron::chebyshev_center", r.status);
  ball.center = r.x.head(n);
  ball.radius = std::max(0.0, r.x(n));
  return ball;
}

double Polyhedron::support(VectorCRef direction) const {
  check_size(direction, dim_, "direction");
  check_finite(direction, "direction");
  LpSolver lp = detail::make_lp(*this);
  const LpResult r = lp.maximize(direction);
  switch (r.status) {
    case LpStatus::Optimal: return r.objective;
    case LpStatus::Unbounded: return kInf;
    case LpStatus::Infeasible: return -kInf;
    default: detail::throw_lp_error("Polyhedron::support", r.status);
  }
  return 0;
}

Vector Polyhedron::support_all(MatrixCRef directions) const {
  if (directions.rows() != dim_) {
    throw DimensionError("directions", "expected " + std::to_string(dim_) + " rows, got " +
                                           shape_string(directions.rows(), directions.cols()));
  }
  check_finite(directions, "directions");
  Vector s(directions.cols());
  LpSolver lp = detail::make_lp(*this);
  for (Index k = 0; k < directions.cols(); ++k) {
    const LpResult r = lp.maximize(directions.col(k));
    switch (r.status) {
      case LpStatus::Optimal: s(k) = r.objective; break;
      case LpStatus::Unbounded: s(k) = kInf; break;
      case LpStatus::Infeasible: s(k) = -kInf; break;
      default: detail::throw_lp_error("Polyhedron::support_all", r.status);
    }
  }
  return s;
}

Polyhedron Polyhedron::remove_redundant(double tol) const {
  if (!(tol >= 0) || !std::isfinite(tol)) {
    throw InvalidArgument("tol", "expected a non-negative finite tolerance");
  }
  if (is_empty()) return detail::canonical_empty(dim_);

  Matrix Hn, En;
  Vector hn, en;
  bool ok_ineq = true, ok_eq = true;
  normalise_rows(H_, h_, false, tol, Hn, hn, ok_ineq);
  normalise_rows(H_eq_, h_eq_, true, tol, En, en, ok_eq);
  if (!ok_ineq || !ok_eq) return detail::canonical_empty(dim_);

  // Duplicated rows (same unit normal): keep the tightest; equalities also match ±rows.
  constexpr double kSame = 1e-12;
  std::vector<bool> alive(static_cast<size_t>(Hn.rows()), true);
  for (Index i = 0; i < Hn.rows(); ++i) {
    if (!alive[static_cast<size_t>(i)]) continue;
    for (Index k = i + 1; k < Hn.rows(); ++k) {
      if (alive[static_cast<size_t>(k)] && (Hn.row(i) - Hn.row(k)).cwiseAbs().maxCoeff() <= kSame) {
        hn(i) = std::min(hn(i), hn(k));
        alive[static_cast<size_t>(k)] = false;
      }
    }
  }
  std::vector<Index> eq_keep;
  for (Index i = 0; i < En.rows(); ++i) {
    bool dup = false;
    for (Index k : eq_keep) {
      if ((En.row(i) - En.row(k)).cwiseAbs().maxCoeff() <= kSame ||
          (En.row(i) + En.row(k)).cwiseAbs().maxCoeff() <= kSame) {
        dup = true;
        break;
      }
    }
    if (!dup) eq_keep.push_back(i);
  }
  Matrix E(static_cast<Index>(eq_keep.size()), dim_);
  Vector e(E.rows());
  for (size_t k = 0; k < eq_keep.size(); ++k) {
    E.row(static_cast<Index>(k)) = En.row(eq_keep[k]);
    e(static_cast<Index>(k)) = en(eq_keep[k]);
  }
  std::vector<Index> rows;
  for (Index i = 0; i < Hn.rows(); ++i) {
    if (alive[static_cast<size_t>(i)]) rows.push_back(i);
  }
  Matrix Hd(static_cast<Index>(rows.size()), dim_);
  Vector hd(Hd.rows());
  for (size_t k = 0; k < rows.size(); ++k) {
    Hd.row(static_cast<Index>(k)) = Hn.row(rows[k]);
    hd(static_cast<Index>(k)) = hn(rows[k]);
  }

  // One LP per row: maximise H_i x over the kept rows with row i relaxed by 1 (unit-norm rows,
  // so the relaxation is a unit distance and keeps the LP bounded in H_i). Rows found redundant
  // are disabled at once, so later LPs see the smaller system. On an LP failure the row is kept
  // (keeping a row is always safe).
  LpSolver lp;
  lp.load(Hd, hd, E, e);
  std::vector<Index> kept;
  for (Index i = 0; i < Hd.rows(); ++i) {
    if (progress_enabled()) {
      report_progress("removing redundant rows: LP " + std::to_string(i + 1) + " of " +
                      std::to_string(Hd.rows()) + ", " + std::to_string(kept.size()) + " kept");
    }
    lp.set_upper(i, hd(i) + 1.0);
    const LpResult r = lp.maximize(Hd.row(i).transpose());
    if (r.status == LpStatus::Optimal && r.objective <= hd(i) + tol) {
      lp.set_upper(i, kInf);
    } else {
      lp.set_upper(i, hd(i));
      kept.push_back(i);
    }
  }
  Matrix Hk(static_cast<Index>(kept.size()), dim_);
  Vector hk(Hk.rows());
  for (size_t k = 0; k < kept.size(); ++k) {
    Hk.row(static_cast<Index>(k)) = Hd.row(kept[k]);
    hk(static_cast<Index>(k)) = hd(kept[k]);
  }
  return Polyhedron(Hk, hk, E, e);
}

bool Polyhedron::is_subset_of(const Polyhedron& other, double tol) const {
  if (other.dim() != dim_) {
    throw DimensionError("other", "expected a polyhedron of dimension " + std::to_string(dim_) +
                                      ", got dimension " + std::to_string(other.dim()));
  }
  if (!(tol >= 0) || !std::isfinite(tol)) {
    throw InvalidArgument("tol", "expected a non-negative finite tolerance");
  }
  LpSolver lp = detail::make_lp(*this);
  auto within = [&](const Eigen::RowVectorXd& row, double bound) {
    const LpResult r = lp.maximize(row.transpose());
    if (r.status == LpStatus::Infeasible) return true;  // empty ⊆ anything
    if (r.status == LpStatus::Unbounded) return false;
    if (r.status != LpStatus::Optimal) detail::throw_lp_error("Polyhedron::is_subset_of", r.status);
    return r.objective <= bound + tol * std::max(1.0, row.norm());
  };
  for (Index i = 0; i < other.num_constraints(); ++i) {
    if (!within(other.H().row(i), other.h()(i))) return false;
  }
  for (Index i = 0; i < other.num_equalities(); ++i) {
    if (!within(other.H_eq().row(i), other.h_eq()(i))) return false;
    if (!within(-other.H_eq().row(i), -other.h_eq()(i))) return false;
  }
  return true;
}

bool Polyhedron::equals(const Polyhedron& other, double tol) const {
  return is_subset_of(other, tol) && other.is_subset_of(*this, tol);
}

Matrix Polyhedron::vertices_2d() const {
  if (dim_ != 2) {
    throw DimensionError("P", "vertices_2d() expects a 2-D polyhedron, got dimension " +
                                  std::to_string(dim_) + " (use project_2d(i, j))");
  }
  return project_2d(0, 1).vertices();
}

Polyhedron Polyhedron::project(const std::vector<Index>& coords) const {
  if (coords.empty()) throw InvalidArgument("coords", "expected at least one coordinate");
  std::vector<bool> chosen(static_cast<size_t>(dim_), false);
  for (Index c : coords) {
    check_index(c, dim_, "coords");
    if (chosen[static_cast<size_t>(c)]) {
      throw InvalidArgument("coords", "coordinate " + std::to_string(c) + " appears twice");
    }
    chosen[static_cast<size_t>(c)] = true;
  }
  const Index k = static_cast<Index>(coords.size());
  if (is_empty()) return detail::canonical_empty(k);

  // Work on the columns in the order [coords..., eliminated...].
  std::vector<Index> order(coords.begin(), coords.end());
  for (Index c = 0; c < dim_; ++c) {
    if (!chosen[static_cast<size_t>(c)]) order.push_back(c);
  }
  Matrix H(H_.rows(), dim_), E(H_eq_.rows(), dim_);
  for (Index c = 0; c < dim_; ++c) {
    H.col(c) = H_.col(order[static_cast<size_t>(c)]);
    E.col(c) = H_eq_.col(order[static_cast<size_t>(c)]);
  }
  Vector h = h_, e = h_eq_;
  Polyhedron current = Polyhedron(H, h, E, e).remove_redundant();

  // Eliminate the last column repeatedly (Fourier–Motzkin), substituting with an equality when
  // one involves the variable.
  for (Index cols = dim_; cols > k; --cols) {
    H = current.H();
    h = current.h();
    E = current.H_eq();
    e = current.h_eq();
    const Index last = cols - 1;
    Index pivot = -1;
    double best = 1e-9;
    for (Index r = 0; r < E.rows(); ++r) {
      if (std::abs(E(r, last)) > best) {
        best = std::abs(E(r, last));
        pivot = r;
      }
    }
    Matrix Hnew, Enew;
    Vector hnew, enew;
    if (pivot >= 0) {
      // x_last = (e_p − E_p,rest x_rest) / E_p,last, substituted everywhere.
      const Eigen::RowVectorXd prow = E.row(pivot) / E(pivot, last);
      const double prhs = e(pivot) / E(pivot, last);
      Hnew = H.leftCols(last) - H.col(last) * prow.head(last);
      hnew = h - H.col(last) * prhs;
      Matrix Erest(E.rows() - 1, last);
      Vector erest(E.rows() - 1);
      for (Index r = 0, q = 0; r < E.rows(); ++r) {
        if (r == pivot) continue;
        Erest.row(q) = E.row(r).head(last) - E(r, last) * prow.head(last);
        erest(q++) = e(r) - E(r, last) * prhs;
      }
      Enew = Erest;
      enew = erest;
    } else {
      std::vector<Index> pos, neg, zero;
      for (Index r = 0; r < H.rows(); ++r) {
        if (H(r, last) > 1e-12) {
          pos.push_back(r);
        } else if (H(r, last) < -1e-12) {
          neg.push_back(r);
        } else {
          zero.push_back(r);
        }
      }
      const Index rows = static_cast<Index>(zero.size() + pos.size() * neg.size());
      Hnew.resize(rows, last);
      hnew.resize(rows);
      Index q = 0;
      for (Index r : zero) {
        Hnew.row(q) = H.row(r).head(last);
        hnew(q++) = h(r);
      }
      for (Index p : pos) {
        for (Index nn : neg) {
          const double wp = 1.0 / H(p, last), wn = -1.0 / H(nn, last);
          Hnew.row(q) = wp * H.row(p).head(last) + wn * H.row(nn).head(last);
          hnew(q++) = wp * h(p) + wn * h(nn);
        }
      }
      Enew = E.leftCols(last);
      enew = e;
    }
    current = Polyhedron(Hnew, hnew, Enew, enew).remove_redundant();
  }
  return current;
}

}  // namespace trackmpc::sets
