// The automatic choice condensed vs sparse (settings.condensing = Auto with the DenseActiveSet
// backend, the defaults; src/mpc/auto_choice.hpp, docs/qp.md "Automatic choice: condensed or
// sparse"): the rule on small and large sizes, the controllers' report of the solver that runs
// (backend(), result.qp.condensing), and the sparse choice giving the closed loop of the
// condensed path and of the Riccati IPM chosen by hand.
#include <gtest/gtest.h>

#include <iostream>

#include "mpc/auto_choice.hpp"
#include "mpc/common.hpp"
#include "mpc/mpc_test_systems.hpp"
#include "support/alloc_counter.hpp"
#include "trackmpc/mpc.hpp"

using namespace trackmpc;
using namespace trackmpc::mpc;
using test::double_integrator;
using test::seed_constraints;
using test::vec;

namespace {

// The sizes of a horizon-N OcpQp with n states, m bounded inputs and n bounded states per stage.
detail::CondensedSizes sizes(Index N, Index n, Index m) {
  detail::CondensedSizes s;
  s.N = N;
  s.nz = N * m;
  s.rows = N * n;
  s.n_u = N * m;
  return s;
}

// A double integrator (one input) whose terminal weight and input weight are tiny: the last
// input moves only x(N), so its curvature is ~1e-10 in the condensed Hessian, plain or
// pre-stabilised (Λ_{N−1} = R + BᵀP B), against O(1) for the first inputs.
model::LinearModel ill_model() {
  Matrix A(2, 2), B(2, 1), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0.5, 1;
  C << 1, 0;
  return model::LinearModel(A, B, C);
}
TrackingMpc ill_conditioned(qp::Condensing c, qp::Backend b) {
  TrackingMpcSettings s;
  s.horizon = 12;
  s.terminal = TerminalKind::None;
  s.R = 1e-10 * Matrix::Identity(1, 1);
  s.P = 1e-10 * Matrix::Identity(2, 2);
  s.condensing = c;
  s.backend = b;
  s.qp.tol_primal = s.qp.tol_dual = 1e-12;  // both paths to the same tight tolerances
  s.qp.tol_complementarity = 1e-13;
  return TrackingMpc(ill_model(), Constraints::symmetric_box(2, 5.0, 1, 0.3), s);
}

}  // namespace

// The size clause (memory): small and medium sizes stay condensed; it fires where the plain and
// the pre-stabilised condensations together exceed the bound, exactly there.
TEST(AutoChoice, RuleOnSmallAndLargeSizes) {
  EXPECT_FALSE(detail::sparse_by_memory(sizes(3, 2, 2)));    // the seed
  EXPECT_FALSE(detail::sparse_by_memory(sizes(600, 2, 2)));  // 1200 variables, 1200 rows
  EXPECT_FALSE(detail::sparse_by_memory(sizes(100, 12, 4)));
  // n = m = 2 (nz = rows = n_u = 2N): 8·(6·4 + 4·4 + 16)N² + 8·(6·4 + 4·8 + 36)N² = 1184 N²
  // bytes, above 2 GiB from N = 1347 on.
  EXPECT_FALSE(detail::sparse_by_memory(sizes(1346, 2, 2)));
  EXPECT_TRUE(detail::sparse_by_memory(sizes(1347, 2, 2)));
  EXPECT_TRUE(detail::sparse_by_memory(sizes(3000, 12, 4)));
  EXPECT_STREQ(detail::to_string(detail::AutoReason::Conditioning), "conditioning");
}

// The seed's short horizon: Auto keeps the plain condensed QP and the dense active set, and
// says so; a backend chosen by hand is reported as it is.
TEST(AutoChoice, SeedStaysCondensedAndReportsIt) {
  TrackingMpcSettings s;
  TrackingMpc mpc(double_integrator(), seed_constraints(), s);
  EXPECT_EQ(mpc.backend(), qp::Backend::DenseActiveSet);
  EXPECT_EQ(mpc.condensing(), qp::Condensing::Plain);
  EXPECT_EQ(mpc.control(vec({2.91, -1.83}), vec({-2.0})).qp.condensing, qp::Condensing::Plain);
  MpcForTrackingSettings ms;
  ms.backend = qp::Backend::RiccatiIpm;
  MpcForTracking mft(double_integrator(), seed_constraints(), ms);
  EXPECT_EQ(mft.backend(), qp::Backend::RiccatiIpm);
  EXPECT_EQ(mft.condensing(), qp::Condensing::None);
}

// An ill-conditioned QP (plain and pre-stabilised condensed Hessians both above 1e8): Auto
// chooses the sparse path (the Riccati IPM on the OcpQp), reports it, and its closed loop is the
// one of the IPM chosen by hand (the same solver on the same QP) and agrees with the
// pre-stabilised condensed path to 1e-8 in the applied input; allocation-free per call. Plain
// condensing asked for by hand stays on the dense active set.
TEST(AutoChoice, IllConditionedGoesSparseWithTheSameClosedLoop) {
  TrackingMpc a = ill_conditioned(qp::Condensing::Auto, qp::Backend::DenseActiveSet);
  TrackingMpc ipm = ill_conditioned(qp::Condensing::Auto, qp::Backend::RiccatiIpm);
  TrackingMpc pre = ill_conditioned(qp::Condensing::Prestabilised, qp::Backend::DenseActiveSet);
  EXPECT_EQ(a.backend(), qp::Backend::RiccatiIpm);
  EXPECT_EQ(a.condensing(), qp::Condensing::None);
  EXPECT_EQ(pre.backend(), qp::Backend::DenseActiveSet);
  EXPECT_EQ(ill_conditioned(qp::Condensing::Plain, qp::Backend::DenseActiveSet).backend(),
            qp::Backend::DenseActiveSet);
  const Vector r = vec({2.0});
  const model::LinearModel mdl = ill_model();
  Vector x = vec({-3.0, 0.5}), xa = x, tmp(2);
  double du_ipm = 0.0, du_pre = 0.0;
  int failures = 0;
  std::size_t allocations = 0;
  for (int k = 0; k < 40; ++k) {
    const test::AllocationCounter counter;
    const TrackingMpcResult& ra = a.control(xa, r);
    allocations += counter.count();
    const TrackingMpcResult& ri = ipm.control(xa, r);
    const TrackingMpcResult& rp = pre.control(xa, r);
    failures += (ra.status == Status::Optimal ? 0 : 1) + (rp.status == Status::Optimal ? 0 : 1);
    EXPECT_EQ(ra.qp.condensing, qp::Condensing::None);
    du_ipm = std::max(du_ipm, (ra.u - ri.u).cwiseAbs().maxCoeff());
    du_pre = std::max(du_pre, (ra.u - rp.u).cwiseAbs().maxCoeff());
    tmp.noalias() = mdl.A() * xa;
    tmp.noalias() += mdl.B() * ra.u;
    xa = tmp;
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_LT((xa - r(0) * vec({1.0, 0.0})).norm(), 1e-3);  // the loop reached r
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(du_ipm, 0.0);
  EXPECT_LE(du_pre, 1e-8);
  std::cout << "[ auto ] ill-conditioned loop: max|u_auto − u_ipm| = " << du_ipm
            << ", max|u_auto − u_prestabilised| = " << du_pre << "\n";
}
