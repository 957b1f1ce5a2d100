#include "trackmpc/qp/problem.hpp"

#include <string>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::qp {
namespace {
std::string item(const char* name, std::size_t k) {
  return std::string(name) + "[" + std::to_string(k) + "]";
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
    check_shape(A[k], dims[k + 1].nx, dims[k].nx, item("A", k));
    check_shape(B[k], dims[k + 1].nx, dims[k].nu, item("B", k));
    check_size(b[k], dims[k + 1].nx, item("b", k));
    check_finite(A[k], item("A", k));
    check_finite(B[k], item("B", k));
    check_finite(b[k], item("b", k));
  }
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index nx = dims[k].nx, nu = dims[k].nu, ng = dims[k].ng;
    check_shape(Q[k], nx, nx, item("Q", k));
    check_shape(S[k], nu, nx, item("S", k));
    check_shape(R[k], nu, nu, item("R", k));
    check_size(q[k], nx, item("q", k));
    check_size(r[k], nu, item("r", k));
    check_finite(S[k], item("S", k));
    check_finite(q[k], item("q", k));
    check_finite(r[k], item("r", k));
    Matrix H(nx + nu, nx + nu);
    H << Q[k], S[k].transpose(), S[k], R[k];
    check_positive_semidefinite(H, item("[Q S'; S R]", k));
    check_size(x_lb[k], nx, item("x_lb", k));
    check_size(x_ub[k], nx, item("x_ub", k));
    check_bounds(x_lb[k], x_ub[k], item("x bounds", k));
    check_size(u_lb[k], nu, item("u_lb", k));
    check_size(u_ub[k], nu, item("u_ub", k));
    check_bounds(u_lb[k], u_ub[k], item("u bounds", k));
    check_shape(D[k], ng, nx, item("D", k));
    check_shape(E[k], ng, nu, item("E", k));
    check_finite(D[k], item("D", k));
    check_finite(E[k], item("E", k));
    check_size(g_lb[k], ng, item("g_lb", k));
    check_size(g_ub[k], ng, item("g_ub", k));
    check_bounds(g_lb[k], g_ub[k], item("g bounds", k));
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

void DenseQp::validate_except_definiteness() const {
  const Index n = H.rows();
  check_square(H, "H");
  check_finite(H, "H");
  check_symmetric(H, "H");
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

}  // namespace trackmpc::qp
