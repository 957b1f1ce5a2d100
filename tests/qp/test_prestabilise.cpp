// Pre-stabilised condensing (qp::Prestabiliser): the transformed OcpQp is the same problem
// (same optimal inputs), its condensed Hessian is block diagonal and well conditioned where the
// plain one is not, and the per-sample path does not allocate.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "qp_test_util.hpp"
#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/riccati_ipm.hpp"

namespace trackmpc::qp {
namespace {

using test::Rng;

double true_condition(const Matrix& H) {
  const Eigen::SelfAdjointEigenSolver<Matrix> es(H);
  return es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
}

// Inputs of a dense solution in the layout of `c`, as one vector per stage.
Vector inputs_of(const Condenser& c, const OcpQp& ocp, const Vector& z) {
  return z.head(c.input_offset(ocp.horizon() - 1) + ocp.dims[ocp.dims.size() - 2].nu);
}

// A chain of three integrators (position, velocity, acceleration driven by jerk) sampled at
// 0.3 s: plain condensing over N = 100 predicts with A^k, whose entries grow as k², and its
// condensed Hessian is ill conditioned. Box bounds on every state and on the input.
OcpQp jerk_chain(int N, const Vector& x0) {
  const Index n = 3, m = 1;
  const double h = 0.3;
  Matrix A(n, n), B(n, m);
  A << 1, h, h * h / 2, 0, 1, h, 0, 0, 1;
  B << h * h * h / 6, h * h / 2, h;
  std::vector<StageDims> dims(static_cast<std::size_t>(N + 1), StageDims{n, m, 0});
  dims.back().nu = 0;
  OcpQp qp(dims);
  qp.x0 = x0;
  for (std::size_t k = 0; k < dims.size(); ++k) {
    qp.Q[k] = 2.0 * Matrix::Identity(n, n);
    qp.q[k] = Vector::Zero(n);
    if (k > 0) {
      qp.x_lb[k] = Vector::Constant(n, -2.0);
      qp.x_ub[k] = Vector::Constant(n, 2.0);
    }
    if (k + 1 < dims.size()) {
      qp.R[k] = 0.02 * Matrix::Identity(m, m);
      qp.r[k] = Vector::Zero(m);
      qp.u_lb[k] = Vector::Constant(m, -0.4);
      qp.u_ub[k] = Vector::Constant(m, 0.4);
      qp.A[k] = A;
      qp.B[k] = B;
      qp.b[k] = Vector::Zero(n);
    }
  }
  return qp;
}

TEST(Prestabilise, SameOptimalInputsOnRandomQps) {
  Rng rng(20261217);
  int solved = 0;
  for (int trial = 0; trial < 60; ++trial) {
    test::RandomOcp ro = test::random_ocp(rng, rng.integer(1, 8), 4, 3, true);
    const OcpQp& ocp = ro.qp;
    DenseQp plain, dense_v;
    const Condenser c(ocp, plain);
    OcpQp ocp_v;
    const Prestabiliser pre(ocp, ocp_v);
    const Condenser cv(ocp_v, dense_v);
    ASSERT_EQ(dense_v.nz(), plain.nz());
    DenseActiveSetSolver a(plain), b(dense_v);
    // Feasible by construction (bounds around a feasible trajectory): both must be optimal,
    // with the same inputs (the objectives differ by the cost of z = 0 vs v = 0).
    ASSERT_EQ(a.solve(plain), Status::Optimal) << "trial " << trial;
    ASSERT_EQ(b.solve(dense_v), Status::Optimal) << "trial " << trial;
    ++solved;
    Vector u(dense_v.nz());
    pre.recover(ocp, cv, b.solution().z, u);
    EXPECT_LT((inputs_of(c, ocp, u) - inputs_of(c, ocp, a.solution().z)).lpNorm<Eigen::Infinity>(),
              1e-7)
        << "trial " << trial;
  }
  EXPECT_EQ(solved, 60);
}

TEST(Prestabilise, CondensedHessianIsBlockDiagonalAndWellConditioned) {
  const OcpQp ocp = jerk_chain(100, Vector::Zero(3));
  DenseQp plain, dense_v;
  const Condenser c(ocp, plain);
  OcpQp ocp_v;
  const Prestabiliser pre(ocp, ocp_v);
  const Condenser cv(ocp_v, dense_v);
  const double kp = true_condition(plain.H), kv = true_condition(dense_v.H);
  EXPECT_GT(kp, 1e8);
  EXPECT_LT(kv, 1e3);
  // Completion of squares: with the Riccati gains the cost in v has no cross terms.
  const Index nz = dense_v.nz();
  Matrix off = dense_v.H;
  for (Index k = 0; k < nz; ++k) off(k, k) = 0.0;  // m = 1: the blocks are the diagonal
  EXPECT_LT(off.lpNorm<Eigen::Infinity>(), 1e-9 * dense_v.H.diagonal().maxCoeff());
  // The estimate is a lower bound within a small factor.
  for (const Matrix* H : {&plain.H, &dense_v.H}) {
    const double est = condition_estimate(*H), exact = true_condition(*H);
    EXPECT_LE(est, exact * (1.0 + 1e-9));
    EXPECT_GT(est, exact / 10.0);
  }
  EXPECT_GT(pre.gain(0).norm(), 0.0);
}

// The accuracy the change is for: the inputs of the pre-stabilised QP agree with a tightly
// solved interior point on the OcpQp itself to 1e-9 over a closed loop from a state that
// activates the bounds; the plain condensed QP's do not (printed, not asserted).
TEST(Prestabilise, LongHorizonInputsAccurate) {
  Vector x0(3);
  x0 << 1.9, -1.5, 1.0;
  OcpQp ocp = jerk_chain(100, x0);
  DenseQp plain, dense_v;
  Condenser c(ocp, plain);
  OcpQp ocp_v;
  const Prestabiliser pre(ocp, ocp_v);
  Condenser cv(ocp_v, dense_v);
  DenseActiveSetSolver a(plain), b(dense_v);
  QpSettings tight;
  tight.tol_primal = 1e-12;
  tight.tol_dual = 1e-12;
  tight.tol_complementarity = 1e-13;
  tight.warm_start = false;
  tight.max_iterations = 500;
  RiccatiIpm ipm(ocp, tight);
  Vector u(dense_v.nz()), x = x0;
  double err_plain = 0.0, err_pre = 0.0;
  int active_steps = 0;
  for (int step = 0; step < 30; ++step) {
    ocp.x0 = x;
    c.update(ocp, plain);
    pre.update(ocp, ocp_v);
    cv.update(ocp_v, dense_v);
    ASSERT_EQ(a.solve(plain), Status::Optimal);
    ASSERT_EQ(b.solve(dense_v), Status::Optimal);
    ASSERT_EQ(ipm.solve(ocp), Status::Optimal);
    pre.recover(ocp, cv, b.solution().z, u);
    for (Index k = 0; k < ocp.horizon(); ++k) {
      const double want = ipm.solution().u[static_cast<std::size_t>(k)](0);
      err_pre = std::max(err_pre, std::abs(u(c.input_offset(k)) - want));
      err_plain = std::max(err_plain, std::abs(a.solution().z(c.input_offset(k)) - want));
    }
    if (std::abs(u(0)) > 0.4 - 1e-9) ++active_steps;
    x = ocp.A[0] * x + ocp.B[0] * u.head(1);
  }
  EXPECT_GT(active_steps, 0);  // the input bound is active at some steps
  EXPECT_LT(err_pre, 1e-9);
  std::printf("max |u - u_ipm| over 30 steps: plain %.2e, prestabilised %.2e\n", err_plain,
              err_pre);
}

TEST(Prestabilise, PerSamplePathDoesNotAllocate) {
  Vector x0(3);
  x0 << 0.5, 0.2, -0.1;
  OcpQp ocp = jerk_chain(20, x0);
  OcpQp ocp_v;
  const Prestabiliser pre(ocp, ocp_v);
  DenseQp dense_v;
  Condenser cv(ocp_v, dense_v);
  DenseActiveSetSolver b(dense_v);
  Vector u(dense_v.nz());
  ocp.x0(0) = 0.7;
  trackmpc::test::AllocationCounter counter;
  pre.update(ocp, ocp_v);
  cv.update(ocp_v, dense_v);
  const Status st = b.solve(dense_v);
  pre.recover(ocp, cv, b.solution().z, u);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(st, Status::Optimal);
}

TEST(Prestabilise, SingularRiccatiPivotIsAnError) {
  OcpQp ocp = jerk_chain(5, Vector::Zero(3));
  for (auto& R : ocp.R) R.setZero();
  for (auto& Q : ocp.Q) Q.setZero();  // Λ_k = 0 at every stage
  OcpQp out;
  try {
    const Prestabiliser pre(ocp, out);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("Riccati"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace trackmpc::qp
