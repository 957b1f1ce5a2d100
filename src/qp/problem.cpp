#include "trackmpc/qp/problem.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "qp/dense_validation.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::qp {
namespace {
std::string item(const char* name, std::size_t k) {
  return std::string(name) + "[" + std::to_string(k) + "]";
}

// The per-stage checks of OcpQp::validate(): a cheap test first, and the check of check.hpp
// (which throws the error naming "name[k]") only when it fails, so that the names are built
// for error messages only (building them was a quarter of a small problem's condensing set-up).
void stage_shape(MatrixCRef M, Index rows, Index cols, const char* name, std::size_t k) {
  if (M.rows() != rows || M.cols() != cols) check_shape(M, rows, cols, item(name, k));
}
void stage_size(VectorCRef v, Index size, const char* name, std::size_t k) {
  if (v.size() != size) check_size(v, size, item(name, k));
}
void stage_finite(MatrixCRef M, const char* name, std::size_t k) {
  if (!M.allFinite()) check_finite(M, item(name, k));
}
void stage_bounds(VectorCRef lower, VectorCRef upper, const char* name, std::size_t k) {
  bool ok = lower.size() == upper.size();
  for (Index i = 0; ok && i < lower.size(); ++i) ok = lower[i] <= upper[i];  // false for NaN
  if (!ok) check_bounds(lower, upper, item(name, k));
}
}  // namespace

const char* to_string(Backend backend) noexcept {
  switch (backend) {
    case Backend::DenseActiveSet: return "dense_active_set";
    case Backend::RiccatiIpm: return "riccati_ipm";
    case Backend::OcpSolver: return "ocp_solver";
  }
  return "unknown";
}

bool from_string(std::string_view name, Backend& out) noexcept {
  for (Backend b : {Backend::DenseActiveSet, Backend::RiccatiIpm, Backend::OcpSolver}) {
    if (name == to_string(b)) {
      out = b;
      return true;
    }
  }
  return false;
}

const char* to_string(Condensing condensing) noexcept {
  switch (condensing) {
    case Condensing::Auto: return "auto";
    case Condensing::Plain: return "plain";
    case Condensing::Prestabilised: return "prestabilised";
    case Condensing::None: return "none";
  }
  return "unknown";
}

bool from_string(std::string_view name, Condensing& out) noexcept {
  for (Condensing c : {Condensing::Auto, Condensing::Plain, Condensing::Prestabilised}) {
    if (name == to_string(c)) {
      out = c;
      return true;
    }
  }
  return false;
}

OcpQp::OcpQp(const std::vector<StageDims>& d) : dims(d) {
  if (dims.size() < 2) {
    throw InvalidArgument(
        "dims", "expected at least 2 stages (horizon N >= 1), got " + std::to_string(dims.size()));
  }
  const std::size_t n_stages = dims.size();
  for (std::size_t k = 0; k < n_stages; ++k) {
    if (dims[k].nx < 0 || dims[k].nu < 0 || dims[k].ng < 0) {
      throw InvalidArgument(item("dims", k), "expected non-negative sizes");
    }
  }
  if (dims.back().nu != 0) {
    throw InvalidArgument(
        item("dims", n_stages - 1),
        "the last stage has no input: expected nu = 0, got " + std::to_string(dims.back().nu));
  }
  A.resize(n_stages - 1);
  B.resize(n_stages - 1);
  b.resize(n_stages - 1);
  for (std::size_t k = 0; k + 1 < n_stages; ++k) {
    A[k] = Matrix::Zero(dims[k + 1].nx, dims[k].nx);
    B[k] = Matrix::Zero(dims[k + 1].nx, dims[k].nu);
    b[k] = Vector::Zero(dims[k + 1].nx);
  }
  Q.resize(n_stages);
  S.resize(n_stages);
  R.resize(n_stages);
  q.resize(n_stages);
  r.resize(n_stages);
  x_lb.resize(n_stages);
  x_ub.resize(n_stages);
  u_lb.resize(n_stages);
  u_ub.resize(n_stages);
  D.resize(n_stages);
  E.resize(n_stages);
  g_lb.resize(n_stages);
  g_ub.resize(n_stages);
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index nx = dims[k].nx, nu = dims[k].nu, ng = dims[k].ng;
    Q[k] = Matrix::Zero(nx, nx);
    S[k] = Matrix::Zero(nu, nx);
    R[k] = Matrix::Zero(nu, nu);
    q[k] = Vector::Zero(nx);
    r[k] = Vector::Zero(nu);
    x_lb[k] = Vector::Constant(nx, -kInf);
    x_ub[k] = Vector::Constant(nx, kInf);
    u_lb[k] = Vector::Constant(nu, -kInf);
    u_ub[k] = Vector::Constant(nu, kInf);
    D[k] = Matrix::Zero(ng, nx);
    E[k] = Matrix::Zero(ng, nu);
    g_lb[k] = Vector::Constant(ng, -kInf);
    g_ub[k] = Vector::Constant(ng, kInf);
  }
  x0 = Vector::Zero(dims[0].nx);
}

void OcpQp::validate() const {
  const std::size_t n_stages = dims.size();
  if (n_stages < 2) throw InvalidArgument("dims", "expected at least 2 stages (horizon N >= 1)");
  auto count = [&](std::size_t got, std::size_t want, const char* name) {
    if (got != want) {
      throw DimensionError(
          name, "expected " + std::to_string(want) + " stages, got " + std::to_string(got));
    }
  };
  count(A.size(), n_stages - 1, "A");
  count(B.size(), n_stages - 1, "B");
  count(b.size(), n_stages - 1, "b");
  count(Q.size(), n_stages, "Q");
  count(S.size(), n_stages, "S");
  count(R.size(), n_stages, "R");
  count(q.size(), n_stages, "q");
  count(r.size(), n_stages, "r");
  count(x_lb.size(), n_stages, "x_lb");
  count(x_ub.size(), n_stages, "x_ub");
  count(u_lb.size(), n_stages, "u_lb");
  count(u_ub.size(), n_stages, "u_ub");
  count(D.size(), n_stages, "D");
  count(E.size(), n_stages, "E");
  count(g_lb.size(), n_stages, "g_lb");
  count(g_ub.size(), n_stages, "g_ub");
  for (std::size_t k = 0; k + 1 < n_stages; ++k) {
    stage_shape(A[k], dims[k + 1].nx, dims[k].nx, "A", k);
    stage_shape(B[k], dims[k + 1].nx, dims[k].nu, "B", k);
    stage_size(b[k], dims[k + 1].nx, "b", k);
    stage_finite(A[k], "A", k);
    stage_finite(B[k], "B", k);
    stage_finite(b[k], "b", k);
  }
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index nx = dims[k].nx, nu = dims[k].nu, ng = dims[k].ng;
    stage_shape(Q[k], nx, nx, "Q", k);
    stage_shape(S[k], nu, nx, "S", k);
    stage_shape(R[k], nu, nu, "R", k);
    stage_size(q[k], nx, "q", k);
    stage_size(r[k], nu, "r", k);
    stage_finite(S[k], "S", k);
    stage_finite(q[k], "q", k);
    stage_finite(r[k], "r", k);
    // Stages with the previous stage's weights (time-invariant MPC) were tested already.
    const bool same_weights = k > 0 && Q[k - 1].rows() == nx && R[k - 1].rows() == nu &&
                              Q[k] == Q[k - 1] && S[k] == S[k - 1] && R[k] == R[k - 1];
    if (!same_weights) {
      Matrix H(nx + nu, nx + nu);
      H << Q[k], S[k].transpose(), S[k], R[k];
      check_positive_semidefinite(H, item("[Q S'; S R]", k));
    }
    stage_size(x_lb[k], nx, "x_lb", k);
    stage_size(x_ub[k], nx, "x_ub", k);
    stage_bounds(x_lb[k], x_ub[k], "x bounds", k);
    stage_size(u_lb[k], nu, "u_lb", k);
    stage_size(u_ub[k], nu, "u_ub", k);
    stage_bounds(u_lb[k], u_ub[k], "u bounds", k);
    stage_shape(D[k], ng, nx, "D", k);
    stage_shape(E[k], ng, nu, "E", k);
    stage_finite(D[k], "D", k);
    stage_finite(E[k], "E", k);
    stage_size(g_lb[k], ng, "g_lb", k);
    stage_size(g_ub[k], ng, "g_ub", k);
    stage_bounds(g_lb[k], g_ub[k], "g bounds", k);
  }
  check_size(x0, dims[0].nx, "x0");
  check_finite(x0, "x0");
}

namespace {
// The dimension itself, or InvalidArgument naming it before anything is allocated (a negative
// size would reach Eigen's allocator as a huge unsigned one: std::bad_alloc).
Index checked_dimension(Index value, const char* name) {
  if (value < 0) {
    throw InvalidArgument(name, "expected a dimension >= 0, got " + std::to_string(value));
  }
  return value;
}
}  // namespace

DenseQp::DenseQp(Index nz, Index n_eq, Index n_ineq)
    : H(Matrix::Zero(checked_dimension(nz, "nz"), nz)),
      g(Vector::Zero(nz)),
      A_eq(Matrix::Zero(checked_dimension(n_eq, "n_eq"), nz)),
      b_eq(Vector::Zero(n_eq)),
      C(Matrix::Zero(checked_dimension(n_ineq, "n_ineq"), nz)),
      c_lb(Vector::Constant(n_ineq, -kInf)),
      c_ub(Vector::Constant(n_ineq, kInf)),
      z_lb(Vector::Constant(nz, -kInf)),
      z_ub(Vector::Constant(nz, kInf)) {}

void DenseQp::validate() const {
  check_positive_semidefinite(H, "H");
  validate_except_definiteness();
}

namespace {
// x·0 is 0 for a finite x and NaN otherwise, and a sum keeps the NaN: one vectorised pass
// (allFinite() tests entry by entry; with it dense_qp_plainly_valid() took twice as long on
// di_track).
template <typename X>
bool plainly_finite(const X& x) {
  return std::isfinite((x.array() * 0.0).sum());
}

// check_symmetric()'s test on a square, finite H: |H_ij − H_ji| <= kSymmetryTolerance·max(1,
// max|H|).
bool plainly_symmetric(const Matrix& H) {
  const Index n = H.rows();
  const double tol = kSymmetryTolerance * std::max(1.0, n > 0 ? H.cwiseAbs().maxCoeff() : 0.0);
  for (Index j = 0; j < n; ++j) {
    for (Index i = j + 1; i < n; ++i) {
      if (!(std::abs(H(i, j) - H(j, i)) <= tol)) return false;
    }
  }
  return true;
}

// Every condition of validate_except_definiteness() at once, without building argument names
// (the named checks cost a tenth of a small problem's solver set-up): true only if each check
// would pass. H's symmetry only if `symmetry`.
bool dense_qp_plainly_valid(const DenseQp& qp, bool symmetry) {
  const Index n = qp.H.rows();
  if (qp.H.cols() != n || qp.g.size() != n || qp.A_eq.cols() != n || qp.C.cols() != n ||
      qp.b_eq.size() != qp.A_eq.rows() || qp.c_lb.size() != qp.C.rows() ||
      qp.c_ub.size() != qp.C.rows() || qp.z_lb.size() != n || qp.z_ub.size() != n) {
    return false;
  }
  if (!plainly_finite(qp.H) || !plainly_finite(qp.g) || !plainly_finite(qp.A_eq) ||
      !plainly_finite(qp.b_eq) || !plainly_finite(qp.C)) {
    return false;
  }
  if (symmetry && !plainly_symmetric(qp.H)) return false;
  auto ordered = [](const Vector& lo, const Vector& up) {
    for (Index i = 0; i < lo.size(); ++i) {
      if (!(lo[i] <= up[i])) return false;  // false for NaN
    }
    return true;
  };
  return ordered(qp.c_lb, qp.c_ub) && ordered(qp.z_lb, qp.z_ub);
}
}  // namespace

void DenseQp::validate_except_definiteness() const {
  if (dense_qp_plainly_valid(*this, true)) return;
  // Something fails: the named checks, in order, throw the error that names it.
  const Index n = H.rows();
  check_symmetric(H, "H");  // square and finite first (check_square, check_finite)
  check_size(g, n, "g");
  check_finite(g, "g");
  check_shape(A_eq, A_eq.rows(), n, "A_eq");
  check_finite(A_eq, "A_eq");
  check_size(b_eq, A_eq.rows(), "b_eq");
  check_finite(b_eq, "b_eq");
  check_shape(C, C.rows(), n, "C");
  check_finite(C, "C");
  check_size(c_lb, C.rows(), "c_lb");
  check_size(c_ub, C.rows(), "c_ub");
  check_bounds(c_lb, c_ub, "c bounds");
  check_size(z_lb, n, "z_lb");
  check_size(z_ub, n, "z_ub");
  check_bounds(z_lb, z_ub, "z bounds");
}

void OcpQpSolution::resize(const OcpQp& qp) {
  const std::size_t n_stages = qp.dims.size();
  x.resize(n_stages);
  u.resize(n_stages);
  pi.resize(n_stages > 0 ? n_stages - 1 : 0);
  lam_x.resize(n_stages);
  lam_u.resize(n_stages);
  lam_g.resize(n_stages);
  for (std::size_t k = 0; k < n_stages; ++k) {
    x[k] = Vector::Zero(qp.dims[k].nx);
    u[k] = Vector::Zero(qp.dims[k].nu);
    lam_x[k] = Vector::Zero(qp.dims[k].nx);
    lam_u[k] = Vector::Zero(qp.dims[k].nu);
    lam_g[k] = Vector::Zero(qp.dims[k].ng);
    if (k + 1 < n_stages) pi[k] = Vector::Zero(qp.dims[k + 1].nx);
  }
}

void DenseQpSolution::resize(const DenseQp& qp) {
  z = Vector::Zero(qp.nz());
  y_eq = Vector::Zero(qp.n_eq());
  lam_c = Vector::Zero(qp.n_ineq());
  lam_z = Vector::Zero(qp.nz());
}

namespace detail {
void validate_except_definiteness_and_symmetry(const DenseQp& qp) {
  if (!dense_qp_plainly_valid(qp, false)) qp.validate_except_definiteness();
}

bool matrices_plainly_valid(const DenseQp& qp, Index nz, Index n_eq, Index n_ineq) {
  return qp.H.rows() == nz && qp.H.cols() == nz && qp.A_eq.rows() == n_eq && qp.A_eq.cols() == nz &&
         qp.C.rows() == n_ineq && qp.C.cols() == nz && plainly_finite(qp.H) &&
         plainly_finite(qp.A_eq) && plainly_finite(qp.C) && plainly_symmetric(qp.H);
}
}  // namespace detail

}  // namespace trackmpc::qp
