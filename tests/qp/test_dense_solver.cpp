#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "qp_test_util.hpp"
#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/qp/dense_solver.hpp"

namespace trackmpc::qp {
namespace {

using test::kkt_residuals;
using test::Rng;

void expect_kkt(const DenseQp& qp, const DenseActiveSetSolver& solver, double tol,
                const std::string& what) {
  const test::Kkt k = kkt_residuals(qp, solver.solution());
  EXPECT_LE(k.stationarity, tol) << what;
  EXPECT_LE(k.primal, tol) << what;
  EXPECT_LE(k.dual_sign, tol) << what;
  EXPECT_LE(k.complementarity, tol) << what;
}

// Several thousand random strictly convex QPs with a known solution (active set and
// multipliers chosen first): the solver must find z* and satisfy the KKT conditions.
TEST(DenseActiveSet, RandomFeasibleByConstruction) {
  Rng rng(12345);
  int n_cases = 0, n_active = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Index n = rng.integer(1, 14);
    const Index m_eq = rng.integer(0, static_cast<int>(std::min<Index>(3, n - 1)));
    const Index m_c = rng.integer(0, 20);
    const bool degenerate = trial % 3 == 0;
    const test::KnownQp known = test::random_known_qp(rng, n, m_eq, m_c, 1e3, degenerate);
    DenseActiveSetSolver solver(known.qp);
    const Status st = solver.solve(known.qp);
    ASSERT_EQ(st, Status::Optimal) << "trial " << trial << " " << to_string(st);
    expect_kkt(known.qp, solver, 1e-8, "trial " + std::to_string(trial));
    EXPECT_LE((solver.solution().z - known.z_star).lpNorm<Eigen::Infinity>(),
              1e-6 * (1.0 + known.z_star.lpNorm<Eigen::Infinity>()))
        << "trial " << trial;
    EXPECT_LE(solver.info().primal_residual, 1e-9);
    EXPECT_LE(solver.info().dual_residual, 1e-9);
    n_active += static_cast<int>(solver.working_set_size());
    ++n_cases;
  }
  EXPECT_EQ(n_cases, 3000);
  EXPECT_GT(n_active, 3000);  // the problems do exercise the active-set machinery
}

// Hot start: a sequence of QPs sharing H, A_eq, C with changing vectors, solved by one solver
// (hot-started) and by fresh solvers (cold); both must agree and satisfy KKT.
TEST(DenseActiveSet, HotStartSequencesAgreeWithColdSolves) {
  Rng rng(777);
  for (int seq = 0; seq < 150; ++seq) {
    const Index n = rng.integer(2, 12);
    const Index m_eq = rng.integer(0, 2);
    const Index m_c = rng.integer(1, 16);
    test::KnownQp base = test::random_known_qp(rng, n, m_eq, m_c, 1e2, seq % 2 == 0);
    DenseActiveSetSolver hot(base.qp);
    for (int step = 0; step < 12; ++step) {
      DenseQp qp = base.qp;
      const test::KnownQp other = test::random_known_qp(rng, n, m_eq, m_c, 1e2, false);
      // Same matrices, new vectors: keep H, A_eq, C and take a blend of the data vectors.
      qp.g = base.qp.g + 0.5 * rng.uniform() * other.qp.g.norm() * rng.vector(n).normalized();
      // Shift the bounds along a translation δ so that z* + δ stays feasible.
      const Vector delta = 0.3 * rng.uniform() * rng.vector(n);
      const Vector cd = qp.C * delta;
      qp.c_lb += cd;
      qp.c_ub += cd;
      qp.z_lb += delta;
      qp.z_ub += delta;
      qp.b_eq += qp.A_eq * delta;
      ASSERT_EQ(hot.solve(qp), Status::Optimal) << seq << "/" << step;
      DenseActiveSetSolver cold(qp);
      ASSERT_EQ(cold.solve(qp), Status::Optimal);
      expect_kkt(qp, hot, 1e-8, "hot " + std::to_string(seq));
      EXPECT_LE((hot.solution().z - cold.solution().z).lpNorm<Eigen::Infinity>(),
                1e-7 * (1.0 + cold.solution().z.lpNorm<Eigen::Infinity>()));
    }
  }
}

TEST(DenseActiveSet, IllConditionedHessian) {
  Rng rng(4242);
  for (int trial = 0; trial < 400; ++trial) {
    const Index n = rng.integer(2, 12);
    const double cond = std::pow(10.0, rng.uniform(4.0, 8.0));
    const test::KnownQp known =
        test::random_known_qp(rng, n, rng.integer(0, 1), rng.integer(0, 12), cond, trial % 2 == 0);
    QpSettings s;
    s.tol_primal = 1e-8;
    s.tol_dual = 1e-8;
    DenseActiveSetSolver solver(known.qp, s);
    const Status st = solver.solve(known.qp);
    ASSERT_EQ(st, Status::Optimal)
        << "trial " << trial << " cond " << cond << " " << to_string(st) << " prim "
        << solver.info().primal_residual << " dual " << solver.info().dual_residual;
    expect_kkt(known.qp, solver, 1e-8, "trial " + std::to_string(trial));
  }
}

TEST(DenseActiveSet, InfeasibleByConstructionGivesFarkasCertificate) {
  Rng rng(99);
  for (int trial = 0; trial < 1000; ++trial) {
    const Index n = rng.integer(1, 10);
    const Index m_eq = rng.integer(0, static_cast<int>(std::min<Index>(2, n - 1)));
    const DenseQp qp = test::random_infeasible_qp(rng, n, m_eq, rng.integer(0, 6));
    DenseActiveSetSolver solver(qp);
    const Status st = solver.solve(qp);
    ASSERT_EQ(st, Status::PrimalInfeasible) << "trial " << trial << " " << to_string(st) << " n "
                                            << n << " it " << solver.info().iterations;
    double ray = 0, support = 0;
    test::farkas_check(qp, solver.certificate(), ray, support);
    EXPECT_LE(ray, 1e-8) << "trial " << trial;
    EXPECT_LT(support, -1e-9) << "trial " << trial;
  }
}

TEST(DenseActiveSet, InconsistentEqualitiesAreInfeasible) {
  DenseQp qp(2, 2, 0);
  qp.H = Matrix::Identity(2, 2);
  qp.A_eq << 1, 1, 2, 2;
  qp.b_eq << 1, 3;
  DenseActiveSetSolver solver(qp);
  ASSERT_EQ(solver.solve(qp), Status::PrimalInfeasible);
  double ray = 0, support = 0;
  test::farkas_check(qp, solver.certificate(), ray, support);
  EXPECT_LE(ray, 1e-12);
  EXPECT_LT(support, 0.0);
  // Consistent redundant equalities are fine.
  qp.b_eq << 1, 2;
  ASSERT_EQ(solver.solve(qp), Status::Optimal);
  EXPECT_NEAR(solver.solution().z(0), 0.5, 1e-12);
  EXPECT_NEAR(solver.solution().z(1), 0.5, 1e-12);
}

TEST(DenseActiveSet, EqualityRowsOfCAndDegenerateVertex) {
  // min ½‖z − (2, 2)‖² s.t. z1 + z2 = 1 (as a C row with equal bounds), z <= 1, z1 − z2 <= 1:
  // at (1, 0) three constraints meet in R² (degenerate).
  DenseQp qp(2, 0, 2);
  qp.H = Matrix::Identity(2, 2);
  qp.g << -2, -2;
  qp.C << 1, 1, 1, -1;
  qp.c_lb << 1, -kInf;
  qp.c_ub << 1, 1;
  qp.z_ub << 1, 1;
  DenseActiveSetSolver solver(qp);
  ASSERT_EQ(solver.solve(qp), Status::Optimal);
  EXPECT_NEAR(solver.solution().z(0), 0.5, 1e-12);
  EXPECT_NEAR(solver.solution().z(1), 0.5, 1e-12);
  expect_kkt(qp, solver, 1e-12, "equality row");
  qp.g << -10, 4;  // pushes to (1, 0)
  ASSERT_EQ(solver.solve(qp), Status::Optimal);
  EXPECT_NEAR(solver.solution().z(0), 1.0, 1e-12);
  EXPECT_NEAR(solver.solution().z(1), 0.0, 1e-12);
  expect_kkt(qp, solver, 1e-12, "degenerate vertex");
}

TEST(DenseActiveSet, NoAllocationPerSolve) {
  Rng rng(5);
  test::KnownQp known = test::random_known_qp(rng, 12, 2, 18, 1e2, false);
  DenseActiveSetSolver solver(known.qp);
  DenseQp qp = known.qp;
  ASSERT_EQ(solver.solve(qp), Status::Optimal);
  std::vector<Vector> gs;
  for (int i = 0; i < 1000; ++i) gs.push_back(known.qp.g + 2.0 * rng.vector(12));
  int optimal = 0;
  {
    trackmpc::test::AllocationCounter counter;
    for (int i = 0; i < 1000; ++i) {
      qp.g = gs[static_cast<std::size_t>(i)];  // same size: no reallocation
      optimal += solver.solve(qp) == Status::Optimal;
    }
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_EQ(optimal, 1000);
}

// Problems of both storage regimes (the Gram matrix of all rows stored up to 128 rows, its
// entries formed on demand above): the known solution from a cold start, then hot-started
// solves with new vectors that reach a KKT point without a heap allocation.
TEST(DenseActiveSet, BothGramStoragesSolveToKnownSolutionsWithoutAllocating) {
  Rng rng(41);
  for (const Index m_c : {Index{40}, Index{150}}) {  // m = 30 + 2 + m_c rows: 72, 182
    for (int trial = 0; trial < 5; ++trial) {
      test::KnownQp known = test::random_known_qp(rng, 30, 2, m_c, 1e3, trial % 2 == 1);
      DenseActiveSetSolver solver(known.qp);
      ASSERT_EQ(solver.solve(known.qp), Status::Optimal) << m_c << " " << trial;
      EXPECT_LE((solver.solution().z - known.z_star).lpNorm<Eigen::Infinity>(), 1e-8)
          << m_c << " " << trial;
      DenseQp qp = known.qp;
      std::vector<Vector> gs;
      for (int i = 0; i < 50; ++i) gs.push_back(known.qp.g + 0.5 * rng.vector(30));
      int optimal = 0;
      {
        trackmpc::test::AllocationCounter counter;
        for (int i = 0; i < 50; ++i) {
          qp.g = gs[static_cast<std::size_t>(i)];
          optimal += solver.solve(qp) == Status::Optimal;
        }
        EXPECT_EQ(counter.count(), 0u);
      }
      EXPECT_EQ(optimal, 50) << m_c << " " << trial;
      expect_kkt(qp, solver, 1e-8, "hot-started");
    }
  }
}

// Above 128 variables without a stored Gram matrix the solver's products with H and H⁻¹ read
// the Cholesky factor only and its refinement stops at the stationarity residual's rounding
// floor (the path of the long condensed horizons). It cannot share a QP with the stored-Gram
// path (n > 128 means m > 128), so: known solutions from a cold start, well and badly
// conditioned, and hot-started solves of new vectors that equal fresh cold solves of the same
// QP, all without a heap allocation.
TEST(DenseActiveSet, FactorOnlyPathSolvesToKnownSolutionsWithoutAllocating) {
  Rng rng(2027);
  constexpr Index n = 140;
  for (const double cond : {1e2, 1e6}) {
    for (int trial = 0; trial < 3; ++trial) {
      test::KnownQp known = test::random_known_qp(rng, n, 3, 60, cond, trial == 1);
      DenseActiveSetSolver solver(known.qp);
      ASSERT_EQ(solver.solve(known.qp), Status::Optimal) << cond << " " << trial;
      const double scale = std::max(1.0, known.z_star.lpNorm<Eigen::Infinity>());
      EXPECT_LE((solver.solution().z - known.z_star).lpNorm<Eigen::Infinity>(), 1e-8 * scale)
          << cond << " " << trial;
      DenseQp qp = known.qp;
      std::vector<Vector> gs;
      for (int i = 0; i < 10; ++i) gs.push_back(known.qp.g + 0.3 * rng.vector(n));
      std::vector<Vector> hot(gs.size(), Vector::Zero(n));  // sized: no allocation below
      int optimal = 0;
      {
        trackmpc::test::AllocationCounter counter;
        for (std::size_t i = 0; i < gs.size(); ++i) {
          qp.g = gs[i];
          optimal += solver.solve(qp) == Status::Optimal;
          hot[i] = solver.solution().z;
        }
        EXPECT_EQ(counter.count(), 0u);
      }
      EXPECT_EQ(optimal, 10) << cond << " " << trial;
      expect_kkt(qp, solver, 1e-8 * scale, "hot-started");
      for (std::size_t i = 0; i < gs.size(); ++i) {
        qp.g = gs[i];
        DenseActiveSetSolver cold(qp);
        ASSERT_EQ(cold.solve(qp), Status::Optimal) << cond << " " << trial << " " << i;
        EXPECT_LE((cold.solution().z - hot[i]).lpNorm<Eigen::Infinity>(), 1e-8 * scale)
            << cond << " " << trial << " " << i;
      }
    }
  }
}

TEST(DenseActiveSet, WarmStartFromAGuessAndReset) {
  Rng rng(31);
  for (int trial = 0; trial < 100; ++trial) {
    const test::KnownQp known = test::random_known_qp(rng, 8, 1, 10, 1e2, false);
    DenseActiveSetSolver a(known.qp);
    ASSERT_EQ(a.solve(known.qp), Status::Optimal);
    DenseActiveSetSolver b(known.qp);
    b.set_warm_start(a.solution());
    ASSERT_EQ(b.solve(known.qp), Status::Optimal);
    // Starting from the optimal active set, only the confirmation pass is needed.
    EXPECT_EQ(b.info().iterations, 0) << trial;
    EXPECT_LE((a.solution().z - b.solution().z).norm(), 1e-9);
    b.reset_warm_start();
    ASSERT_EQ(b.solve(known.qp), Status::Optimal);
    EXPECT_EQ(b.info().iterations, a.info().iterations);
  }
}

TEST(DenseActiveSet, IterationAndTimeLimits) {
  Rng rng(8);
  test::KnownQp known = test::random_known_qp(rng, 10, 0, 20, 1e2, false);
  DenseActiveSetSolver ref(known.qp);
  ASSERT_EQ(ref.solve(known.qp), Status::Optimal);
  ASSERT_GE(ref.info().iterations, 2);
  QpSettings s;
  s.max_iterations = 1;
  s.warm_start = false;
  DenseActiveSetSolver capped(known.qp, s);
  EXPECT_EQ(capped.solve(known.qp), Status::MaxIterations);
  s.max_iterations = 200;
  s.time_limit_us = 1e-9;
  DenseActiveSetSolver timed(known.qp, s);
  EXPECT_EQ(timed.solve(known.qp), Status::TimeLimit);
}

TEST(DenseActiveSet, BadInputAtSetUp) {
  DenseQp qp(2, 0, 1);
  qp.H = Matrix::Identity(2, 2);
  qp.C << 1, 1;
  // InvalidArgument naming H, its message containing `phrase`.
  auto expect_h_rejected = [](const DenseQp& q, const std::string& phrase) {
    try {
      DenseActiveSetSolver s(q);
      FAIL() << "expected InvalidArgument";
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), "H");
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  };
  // Non-convex H.
  DenseQp bad = qp;
  bad.H(1, 1) = -1.0;
  expect_h_rejected(bad, "positive definite");
  // Positive semidefinite but singular H: needs a regularisation, says so.
  bad = qp;
  bad.H << 1, 1, 1, 1;
  expect_h_rejected(bad, "regularisation");
  // Asymmetric H (tested in the set-up's symmetrisation pass): the named error, also when
  // another argument is wrong too (H is the first check, as in DenseQp::validate()).
  bad = qp;
  bad.H(0, 1) = 0.5;
  expect_h_rejected(bad, "symmetric");
  bad.g = Vector::Zero(3);
  expect_h_rejected(bad, "symmetric");
  bad = qp;
  bad.H(0, 1) = 1e-12;  // within check_symmetric()'s 1e-9·max(1, max|H|): accepted
  EXPECT_NO_THROW(DenseActiveSetSolver{bad});
  bad = qp;
  bad.H(0, 1) = std::nan("");
  EXPECT_THROW(DenseActiveSetSolver{bad}, InvalidArgument);
  bad = qp;
  bad.H = Matrix::Identity(3, 2);
  EXPECT_THROW(DenseActiveSetSolver{bad}, DimensionError);
  bad = qp;
  bad.g = Vector::Zero(3);
  EXPECT_THROW(DenseActiveSetSolver{bad}, DimensionError);
  bad = qp;
  bad.c_lb(0) = 2.0;
  bad.c_ub(0) = 1.0;
  EXPECT_THROW(DenseActiveSetSolver{bad}, InvalidArgument);
  QpSettings s;
  s.max_iterations = -1;
  EXPECT_THROW(DenseActiveSetSolver(qp, s), InvalidArgument);
  EXPECT_THROW(DenseActiveSetSolver(DenseQp(0, 0, 0)), InvalidArgument);
}

TEST(DenseActiveSet, BadInputAtSolve) {
  DenseQp qp(2, 0, 1);
  qp.H = Matrix::Identity(2, 2);
  qp.C << 1, 1;
  qp.c_ub << 1;
  DenseActiveSetSolver solver(qp);
  ASSERT_EQ(solver.solve(qp), Status::Optimal);
  DenseQp bad = qp;
  bad.g(0) = std::nan("");
  EXPECT_EQ(solver.solve(bad), Status::InvalidInput);
  bad = qp;
  bad.c_lb(0) = 3.0;
  EXPECT_EQ(solver.solve(bad), Status::InvalidInput);
  bad = qp;
  bad.z_ub(1) = std::nan("");
  EXPECT_EQ(solver.solve(bad), Status::InvalidInput);
  bad = qp;
  bad.g = Vector::Zero(3);
  EXPECT_EQ(solver.solve(bad), Status::InvalidInput);
  EXPECT_EQ(solver.info().status, Status::InvalidInput);
  // Still usable afterwards.
  EXPECT_EQ(solver.solve(qp), Status::Optimal);
  DenseActiveSetSolver unset;
  EXPECT_EQ(unset.solve(qp), Status::NotSetUp);
}

TEST(DenseActiveSet, UpdateMatrices) {
  Rng rng(3);
  test::KnownQp a = test::random_known_qp(rng, 6, 1, 8, 10.0, false);
  test::KnownQp b = test::random_known_qp(rng, 6, 1, 8, 10.0, false);
  DenseActiveSetSolver solver(a.qp);
  ASSERT_EQ(solver.solve(a.qp), Status::Optimal);
  solver.update_matrices(b.qp);
  ASSERT_EQ(solver.solve(b.qp), Status::Optimal);
  EXPECT_LE((solver.solution().z - b.z_star).norm(), 1e-8);
  DenseQp wrong(5, 1, 8);
  wrong.H.setIdentity();
  EXPECT_THROW(solver.update_matrices(wrong), DimensionError);
  EXPECT_EQ(solver.solve(b.qp), Status::Optimal);  // a shape error changes nothing
  // An asymmetric H or a NaN in C: the named error, and nothing changes either.
  auto expect_named = [&](const DenseQp& bad, const std::string& name) {
    try {
      solver.update_matrices(bad);
      ADD_FAILURE() << "accepted a bad " << name;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), name) << e.what();
    }
    ASSERT_EQ(solver.solve(b.qp), Status::Optimal);
    EXPECT_LE((solver.solution().z - b.z_star).norm(), 1e-8);
  };
  DenseQp asymmetric = b.qp;
  asymmetric.H(0, 1) += 1e-3;
  expect_named(asymmetric, "H");
  DenseQp nan_c = b.qp;
  nan_c.C(2, 3) = std::nan("");
  expect_named(nan_c, "C");
  // An indefinite H is found by the factorisation, after H's copies are overwritten: the solver
  // refuses to solve until a valid update.
  DenseQp indefinite = b.qp;
  indefinite.H(0, 0) = -1.0;
  EXPECT_THROW(solver.update_matrices(indefinite), InvalidArgument);
  EXPECT_EQ(solver.solve(b.qp), Status::NotSetUp);
  solver.update_matrices(a.qp);
  ASSERT_EQ(solver.solve(a.qp), Status::Optimal);
  EXPECT_LE((solver.solution().z - a.z_star).norm(), 1e-8);
  DenseActiveSetSolver unset;
  EXPECT_THROW(unset.update_matrices(a.qp), InvalidArgument);
}

}  // namespace
}  // namespace trackmpc::qp
