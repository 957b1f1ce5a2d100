// Robustness of the dense active set on hard inputs: the infeasible QP on which it cycled
// (issue 16), near-parallel infeasible rows, certificates under any iteration cap, and the
// automatic iteration cap on medium-sized QPs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "qp/qp_test_util.hpp"
#include "trackmpc/qp/dense_solver.hpp"

namespace trackmpc::qp {
namespace {

using test::Rng;

// The instance of ../shared/regressions/solver/repro_cycling.py (campaign B, seed 20261215,
// ocp:880: a random OcpQp with N = 4, nx = 3, nu = 2 condensed by Condenser): nz = 8, 11 rows,
// every variable boxed, cond(H) = 535. No z satisfies the rows: the least ∞-norm violation
// over all z is 6.0430201 (HiGHS). The solver used to end in MaxIterations at any cap.
DenseQp cycling_qp() {
  DenseQp qp(8, 0, 11);
  qp.H << 296.1283362018887, 177.62909263547607, 129.50497465790392, 52.86328027740008,
      54.821731603252644, 0.6458053599832283, 11.914298783267064, -6.080733678861071,
      177.62909263547607, 115.35877680791839, 91.65498094450268, 42.39996829522568,
      35.260773978214964, 1.6628868383075428, 8.403283158993172, -4.595547580803674,
      129.50497465790392, 91.65498094450268, 93.20826616348268, 51.8861124688963, 34.22661975201085,
      7.5388517323776245, 8.92012921134397, -4.418792170844572, 52.86328027740008,
      42.39996829522568, 51.8861124688963, 38.30308789017575, 23.078705306168914, 9.416228279858352,
      5.769065714160195, -1.9868916857043035, 54.821731603252644, 35.260773978214964,
      34.22661975201085, 23.078705306168914, 26.5340803441973, 8.53593094415303, 4.526139737309009,
      0.0036984307431477403, 0.6458053599832283, 1.6628868383075428, 7.5388517323776245,
      9.416228279858352, 8.53593094415303, 10.290104225074739, 1.908992906554596,
      0.7935357065973369, 11.914298783267064, 8.403283158993172, 8.92012921134397,
      5.769065714160195, 4.526139737309009, 1.908992906554596, 2.560601321684464,
      0.5348437481189464, -6.080733678861071, -4.595547580803674, -4.418792170844572,
      -1.9868916857043035, 0.0036984307431477403, 0.7935357065973369, 0.5348437481189464,
      2.413483467279351;
  qp.g << 2485.9616187049896, 1465.052587490809, 1031.7514386859518, 370.09936553661163,
      426.6596440865794, -18.03457475928272, 92.07049485418877, -52.373392648699465;
  qp.C << 1.3657565125863085, 0.24886682615958716, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5513132204451963,
      0.2227240782599531, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.6430512171785656, -0.22284222573164802,
      0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.0029037747149076587, 0.7464422396032928, 0.0, 0.0, 0.0, 0.0,
      0.0, 0.0, -3.0608062668673295, -1.4628234778735618, -0.0029037747149076587,
      0.7464422396032928, 0.0, 0.0, 0.0, 0.0, 0.06338097760334738, -0.1354629543723559,
      -0.060101940278456556, 0.27705000513339784, 0.5513132204451963, 0.2227240782599531, 0.0, 0.0,
      -2.870871236588281, -2.1449398062342597, -2.199562465409386, -1.189376725992859,
      -0.6430512171785656, -0.22284222573164802, 0.0, 0.0, -4.389177765604883, -3.213301574845124,
      -3.0608062668673295, -1.4628234778735618, -0.0029037747149076587, 0.7464422396032928, 0.0,
      0.0, -0.20395463708721073, 0.025644322445133705, 0.06338097760334738, -0.1354629543723559,
      -0.060101940278456556, 0.27705000513339784, 0.5513132204451963, 0.2227240782599531,
      -3.7756720588405477, -2.561420114379174, -2.870871236588281, -2.1449398062342597,
      -2.199562465409386, -1.189376725992859, -0.6430512171785656, -0.22284222573164802,
      -5.904046835570028, -3.993106091675146, -4.389177765604883, -3.213301574845124,
      -3.0608062668673295, -1.4628234778735618, -0.0029037747149076587, 0.7464422396032928;
  qp.c_lb << -kInf, -kInf, 7.413455484595397, 11.001291126956698, 22.527681890962654,
      -1.8948891355515616, 14.496522543170357, 29.681676194048904, -2.667892285418491, -kInf,
      41.67767165563821;
  qp.c_ub << 4.621571318804973, 5.109764944001693, kInf, 18.97897841512617, 33.451248805270446,
      kInf, 30.09762056156784, 38.135441544431046, 5.165203714907462, 37.1459380321375,
      54.42517210080221;
  qp.z_lb << -2.2615691189098257, -2.1789769077040697, -2.721477391671727, -2.921912885200605,
      -1.0463348348451904, -0.44999935866887525, -0.6459355589555897, -0.6452811013501725;
  qp.z_ub << 1.003869339351413, 0.5672117761163971, 0.4135508256437844, 2.300782373583536,
      2.127044607606246, 2.4324696086197406, 1.9365142391500352, 2.6273187013989423;
  return qp;
}
constexpr double kLeastViolation = 6.043020148509403;

void expect_certificate(const DenseQp& qp, const DenseActiveSetSolver& solver,
                        const std::string& what) {
  double ray = 0.0, support = 0.0;
  test::farkas_check(qp, solver.certificate(), ray, support);
  EXPECT_LE(ray, 1e-9) << what;
  EXPECT_LT(support, 0.0) << what;
}

TEST(DenseRobustness, CyclingInfeasibleQpIsCertifiedAtEveryCap) {
  const DenseQp qp = cycling_qp();
  for (const int cap : {0, 200, 1000, 100000}) {
    QpSettings s;
    s.max_iterations = cap;
    DenseActiveSetSolver solver(qp, s);
    const std::string what = "cap " + std::to_string(cap);
    ASSERT_EQ(solver.solve(qp), Status::PrimalInfeasible) << what;
    expect_certificate(qp, solver, what);
    // info() of an infeasible answer: the violation the certificate proves (every z violates
    // some row by at least this much), at most the true least violation, and its residual.
    EXPECT_GT(solver.info().primal_residual, 1.0) << what;
    EXPECT_LE(solver.info().primal_residual, kLeastViolation * (1.0 + 1e-9)) << what;
    EXPECT_LE(solver.info().dual_residual, 1e-9) << what;
    EXPECT_LT(solver.info().iterations, 50) << what;
    // A hot-started second solve of the same data gives the same answer.
    ASSERT_EQ(solver.solve(qp), Status::PrimalInfeasible) << what;
    expect_certificate(qp, solver, what + " (hot start)");
  }
}

// Two nearly parallel rows a ≥ 1 and (a + δ·d)ᵀz ≤ −1 in a box, among random other rows: GI
// adds the second with a multiplier ~1/δ; the multipliers then outgrow the precision of the
// constraint values unless the near-dependent ray is recognised as a certificate.
TEST(DenseRobustness, NearlyParallelInfeasibleRows) {
  Rng rng(1616);
  int n_cases = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Index n = rng.integer(2, 12);
    const Index m_c = rng.integer(2, 14);
    const double delta = std::pow(10.0, rng.uniform(-9.0, -2.0));
    DenseQp qp(n, 0, m_c);
    qp.H = test::random_spd(rng, n, std::pow(10.0, rng.uniform(0.0, 3.0)));
    qp.g = rng.vector(n);
    qp.C = rng.matrix(m_c, n);
    const Vector a = rng.vector(n);
    qp.C.row(0) = a.transpose();
    qp.C.row(1) = (a + delta * rng.vector(n)).transpose();
    for (Index i = 0; i < m_c; ++i) {
      qp.c_lb(i) = -rng.uniform(1.0, 3.0);
      qp.c_ub(i) = rng.uniform(1.0, 3.0);
    }
    qp.c_lb(0) = rng.uniform(0.5, 2.0);
    qp.c_ub(0) = kInf;
    qp.c_lb(1) = -kInf;
    qp.c_ub(1) = -rng.uniform(0.5, 2.0);
    qp.z_lb.setConstant(-1.0);
    qp.z_ub.setConstant(1.0);
    DenseActiveSetSolver solver(qp);
    const std::string what = "trial " + std::to_string(trial);
    // |δ·dᵀz| ≤ δ‖d‖₁ in the box, far below the gap c_lb(0) − c_ub(1) ≥ 1: infeasible.
    ASSERT_EQ(solver.solve(qp), Status::PrimalInfeasible)
        << what << " it " << solver.info().iterations;
    expect_certificate(qp, solver, what);
    ++n_cases;
  }
  EXPECT_EQ(n_cases, 400);
}

// The feasible counterpart: two nearly parallel rows a and a + δ·d both active at a known
// optimum z* with opposite multipliers ±μ, μ ~ 1/δ (a thin wedge), among random rows. z is the
// sum −w − Σ y_k H⁻¹a_k of terms of size μ, so its rounding can make an inactive row look
// violated by more than the tolerance; adding it then drove the multipliers to 1e15 and
// NumericalFailure (seed 77, trial 107 of Condensing.ExpandedSolutionSatisfiesOcpKkt, the test
// that fails without it). The solver refines z on the working set before it adds a row whose
// violation is within the rounding of that sum; these 300 wedges do not reach that branch (it
// fired 0 times here, 24 times over the qp tests and 611 over the mpc tests): they check the
// answer on the near-parallel geometry itself. δ from 1e-4 to 1e-2 here; below, the working-set
// factorisation loses the Schur complement's digits (condition ~1/δ²): measured on 1000 such QPs
// per decade, 0.1 % not Optimal at δ in [1e-4, 1e-3], 3 % at [1e-5, 1e-4], 62 % at [1e-6, 1e-5]
// (docs/qp.md).
TEST(DenseRobustness, NearlyParallelActiveRowsWithLargeMultipliers) {
  Rng rng(2026);
  double worst = 0.0;
  for (int trial = 0; trial < 300; ++trial) {
    const Index n = rng.integer(4, 24);
    const Index m_c = rng.integer(2, 16);
    const Index k_active = rng.integer(0, static_cast<int>(std::min(m_c, n - 2)));
    const double delta = std::pow(10.0, rng.uniform(-4.0, -2.0));
    const double mu = rng.uniform(0.5, 2.0) / delta;
    DenseQp qp(n, 0, m_c + 2);
    qp.H = test::random_spd(rng, n, std::pow(10.0, rng.uniform(0.0, 4.0)));
    const Vector z = rng.vector(n);
    qp.C.topRows(m_c) = rng.matrix(m_c, n);
    const Vector a = rng.vector(n);
    qp.C.row(m_c) = a.transpose();
    qp.C.row(m_c + 1) = (a + delta * rng.vector(n)).transpose();
    const Vector cz = qp.C * z;
    Vector lam = Vector::Zero(m_c + 2);
    for (Index r = 0; r < m_c; ++r) {
      if (r < k_active) {  // active upper bound, positive multiplier
        qp.c_lb(r) = -kInf;
        qp.c_ub(r) = cz(r);
        lam(r) = rng.uniform(0.1, 3.0);
      } else {  // inactive with a margin
        qp.c_lb(r) = cz(r) - rng.uniform(0.05, 2.0);
        qp.c_ub(r) = cz(r) + rng.uniform(0.05, 2.0);
      }
    }
    qp.c_lb(m_c) = -kInf;  // the wedge: aᵀz ≤ aᵀz*, multiplier +μ ...
    qp.c_ub(m_c) = cz(m_c);
    lam(m_c) = mu;
    qp.c_lb(m_c + 1) = cz(m_c + 1);  // ... and (a + δd)ᵀz ≥ (a + δd)ᵀz*, multiplier −μ
    qp.c_ub(m_c + 1) = kInf;
    lam(m_c + 1) = -mu;
    for (Index i = 0; i < n; ++i) {
      qp.z_lb(i) = z(i) - rng.uniform(0.5, 2.0);
      qp.z_ub(i) = z(i) + rng.uniform(0.5, 2.0);
    }
    qp.g = -(qp.H * z + qp.C.transpose() * lam);  // the KKT conditions hold at (z*, λ)
    DenseActiveSetSolver solver(qp);
    const std::string what = "trial " + std::to_string(trial) + " δ = " + std::to_string(delta);
    ASSERT_EQ(solver.solve(qp), Status::Optimal) << what;
    // H ≻ 0 and z* satisfies the KKT conditions: z* is the unique minimiser.
    const double err =
        (solver.solution().z - z).lpNorm<Eigen::Infinity>() / (1.0 + z.lpNorm<Eigen::Infinity>());
    const test::Kkt kkt = test::kkt_residuals(qp, solver.solution());
    EXPECT_LE(kkt.primal, 1e-9) << what;
    EXPECT_LE(kkt.stationarity, 1e-9) << what;
    worst = std::max(worst, err);
  }
  std::printf("[robustness] nearly parallel active rows, 300 QPs: max relative |z − z*| = %.1e\n",
              worst);
}

// Scaled duplicates of a QP's rows, their bounds shifted by 1e-13..1e-7: a duplicate depends on
// the working set and decides by a hair, and its computed violation can be the iterate's
// rounding. Such a row is added only after z and y are refined on the working set (add_row()
// returns Working); without that, on these 3000 QPs (portable build), 61 were not Optimal,
// with it 38, and 27 since the sweep inverts H on its lower triangle (docs/qp.md). Every Optimal
// answer is primal feasible to the documented tolerance, stationary and complementary to 1e-8.
// Complementarity is part of the acceptance test through the working set's rows, which must be at
// their bounds (accept()): before, 6 of the Optimal answers had a working-set row up to 4e-6 inside
// its bound, a complementarity error up to 1.4e-6.
TEST(DenseRobustness, DuplicatedRowsWithShiftedBounds) {
  Rng rng(4711);
  int not_optimal = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Index n = rng.integer(2, 40);
    const Index m_c = rng.integer(1, static_cast<int>(n));
    const double cond = std::pow(10.0, rng.uniform(0.0, 6.0));
    const test::KnownQp known = test::random_known_qp(rng, n, 0, m_c, cond, trial % 2 == 0);
    const Index extra = rng.integer(1, 6);
    DenseQp qp(n, 0, m_c + extra);
    qp.H = known.qp.H;
    qp.g = known.qp.g;
    qp.z_lb = known.qp.z_lb;
    qp.z_ub = known.qp.z_ub;
    qp.C.topRows(m_c) = known.qp.C;
    qp.c_lb.head(m_c) = known.qp.c_lb;
    qp.c_ub.head(m_c) = known.qp.c_ub;
    for (Index e = 0; e < extra; ++e) {
      const Index r = rng.integer(0, static_cast<int>(m_c - 1));
      const double scale = rng.uniform(0.5, 2.0);
      const double shift = std::pow(10.0, rng.uniform(-13.0, -7.0)) * (rng.integer(0, 1) ? 1 : -1);
      const double lb = known.qp.c_lb(r), ub = known.qp.c_ub(r);
      qp.C.row(m_c + e) = scale * known.qp.C.row(r);
      qp.c_lb(m_c + e) = std::isfinite(lb) ? scale * lb + shift : -kInf;
      qp.c_ub(m_c + e) = std::isfinite(ub) ? scale * ub + shift : kInf;
      if (qp.c_lb(m_c + e) > qp.c_ub(m_c + e)) std::swap(qp.c_lb(m_c + e), qp.c_ub(m_c + e));
    }
    DenseActiveSetSolver solver(qp);
    const Status st = solver.solve(qp);
    if (st != Status::Optimal) {
      ++not_optimal;
      // Feasible by construction: never called infeasible.
      EXPECT_TRUE(st == Status::NumericalFailure || st == Status::MaxIterations)
          << "trial " << trial << " " << to_string(st);
      continue;
    }
    const test::Kkt kkt = test::kkt_residuals(qp, solver.solution());
    // Feasible to the documented tolerance: the largest violation (absolute) at most
    // tol_primal·max(1, ‖Cz‖∞, ‖z‖∞); and relative to each row's bounds to 1e-7.
    const Vector& z = solver.solution().z;
    const Vector cz = qp.C * z;
    double violation = 0.0;
    for (Index i = 0; i < cz.size(); ++i) {
      violation = std::max({violation, qp.c_lb(i) - cz(i), cz(i) - qp.c_ub(i)});
    }
    for (Index i = 0; i < n; ++i) {
      violation = std::max({violation, qp.z_lb(i) - z(i), z(i) - qp.z_ub(i)});
    }
    const double scale = std::max({1.0, cz.lpNorm<Eigen::Infinity>(), z.lpNorm<Eigen::Infinity>()});
    EXPECT_LE(violation, QpSettings{}.tol_primal * scale) << "trial " << trial;
    EXPECT_LE(kkt.primal, 1e-7) << "trial " << trial;
    EXPECT_LE(kkt.stationarity, 1e-8) << "trial " << trial;
    EXPECT_LE(kkt.dual_sign, 1e-8) << "trial " << trial;
    EXPECT_LE(kkt.complementarity, 1e-8) << "trial " << trial;
  }
  std::printf("[robustness] duplicated rows, 3000 QPs: %d not Optimal\n", not_optimal);
  // 61 without the refinement before a dependent row (session 12's build), 27 now. The count
  // moves with the set-up's rounding (writing the sweep's row k as X(k,j)·(1/d) instead of
  // s_j·r, 1–2 ulp, gave 38), so the bound leaves room for that.
  EXPECT_LE(not_optimal, 50);
}

// Whatever the cap, an answer PrimalInfeasible carries a valid certificate and a feasible QP is
// never called infeasible (the certificate is checked, not assumed).
TEST(DenseRobustness, StatusesUnderSmallCapsAreSound) {
  Rng rng(4242);
  for (int trial = 0; trial < 300; ++trial) {
    const Index n = rng.integer(1, 10);
    const bool infeasible = trial % 2 == 0;
    const DenseQp qp =
        infeasible ? test::random_infeasible_qp(rng, n, 0, rng.integer(0, 6))
                   : test::random_known_qp(rng, n, 0, rng.integer(0, 12), 1e3, trial % 3 == 0).qp;
    for (int cap = 1; cap <= 12; ++cap) {
      QpSettings s;
      s.max_iterations = cap;
      DenseActiveSetSolver solver(qp, s);
      const Status st = solver.solve(qp);
      const std::string what = "trial " + std::to_string(trial) + " cap " + std::to_string(cap);
      if (infeasible) {
        ASSERT_TRUE(st == Status::PrimalInfeasible || st == Status::MaxIterations) << what;
        if (st == Status::PrimalInfeasible) expect_certificate(qp, solver, what);
      } else {
        ASSERT_TRUE(st == Status::Optimal || st == Status::MaxIterations) << what;
      }
    }
  }
}

// The automatic cap max(200, 10·rows): on random QPs with a known solution, 58–80 variables
// and n/2..2n general rows, a fixed cap of 200 is too small for a good share of them (the
// campaign of issue 16: 2.2 % of its medium QPs), the automatic one solves every one.
TEST(DenseRobustness, AutomaticCapScalesWithRows) {
  Rng rng(2026);
  int over_200 = 0, n_cases = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const Index n = trial % 2 == 0 ? 58 : 80;
    const Index m_c = rng.integer(static_cast<int>(n / 2), static_cast<int>(2 * n));
    const test::KnownQp known = test::random_known_qp(rng, n, 0, m_c, 1e3, trial % 3 == 0);
    DenseActiveSetSolver solver(known.qp);
    EXPECT_EQ(solver.iteration_cap(), std::max<Index>(200, 10 * (n + m_c)));
    const std::string what = "trial " + std::to_string(trial);
    ASSERT_EQ(solver.solve(known.qp), Status::Optimal) << what;
    EXPECT_LE((solver.solution().z - known.z_star).lpNorm<Eigen::Infinity>(),
              1e-6 * (1.0 + known.z_star.lpNorm<Eigen::Infinity>()))
        << what;
    if (solver.info().iterations > 200) ++over_200;
    ++n_cases;
  }
  EXPECT_EQ(n_cases, 120);
  EXPECT_GT(over_200, 5);
  // An explicit cap is kept as given; small problems get the floor.
  QpSettings s;
  s.max_iterations = 7;
  const DenseQp small = cycling_qp();
  EXPECT_EQ(DenseActiveSetSolver(small, s).iteration_cap(), 7);
  EXPECT_EQ(DenseActiveSetSolver(small).iteration_cap(), 200);
}

}  // namespace
}  // namespace trackmpc::qp
