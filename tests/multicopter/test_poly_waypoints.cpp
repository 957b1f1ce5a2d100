// Minimum-derivative waypoint trajectories: theory.md G11, MINCO = Richter = KKT (F.3, F.4),
// the bench energies (bench/README.md section 2), gradients, free ends, bad input, allocations.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "support/alloc_counter.hpp"
#include "trackmpc/core.hpp"
#include "trackmpc/multicopter.hpp"

using namespace trackmpc;
using namespace trackmpc::multicopter;

namespace {

double factorial(int n) {
  return falling_factorial(n, n);
}

// Row of the d-th derivative of a degree-(n−1) polynomial at time tau.
Eigen::RowVectorXd derivative_row(int n, int d, double tau) {
  Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(n);
  for (int k = d; k < n; ++k) row(k) = falling_factorial(k, d) * std::pow(tau, k - d);
  return row;
}

// Richter's Q for ∫(p^(s))² over [0, T], degree n−1 (theory.md F.3).
Eigen::MatrixXd cost_matrix(int n, int s, double T) {
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
  for (int i = s; i < n; ++i)
    for (int j = s; j < n; ++j) {
      const int e = i + j - 2 * s + 1;
      Q(i, j) = falling_factorial(i, s) * falling_factorial(j, s) * std::pow(T, e) / e;
    }
  return Q;
}

struct Problem {
  int s = 3;
  Eigen::Matrix3Xd q;           // 3 x (M+1)
  Vector T;                     // M
  Eigen::Matrix3Xd head, tail;  // 3 x (s−1)
  std::vector<bool> head_free, tail_free;
  int M() const { return static_cast<int>(T.size()); }
};

Problem random_problem(std::mt19937_64& rng, int s, int M) {
  std::uniform_real_distribution<double> u(-2.0, 2.0), ut(0.5, 1.5);
  Problem p;
  p.s = s;
  p.q.resize(3, M + 1);
  for (int j = 0; j <= M; ++j)
    for (int a = 0; a < 3; ++a) p.q(a, j) = u(rng);
  p.T.resize(M);
  for (int i = 0; i < M; ++i) p.T(i) = ut(rng);
  p.head.resize(3, s - 1);
  p.tail.resize(3, s - 1);
  for (int d = 0; d < s - 1; ++d)
    for (int a = 0; a < 3; ++a) {
      p.head(a, d) = u(rng);
      p.tail(a, d) = u(rng);
    }
  p.head_free.assign(static_cast<std::size_t>(s - 1), false);
  p.tail_free.assign(static_cast<std::size_t>(s - 1), false);
  return p;
}

// Full KKT solve: min Σ cᵢᵀQᵢcᵢ s.t. end derivatives (unless free), positions at both ends of
// every segment and continuity of derivatives 0..s−1 at interior knots. The optimum's higher
// smoothness (C^(2s−2)) and the natural conditions at free ends are NOT imposed: they must come
// out of the optimisation.
Eigen::MatrixXd kkt_solve(const Problem& p) {
  const int s = p.s, n = 2 * s, M = p.M(), N = n * M;
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<Eigen::RowVector3d> rhs;
  auto add = [&](int seg, int d, double tau, double sign, Eigen::RowVectorXd& row) {
    row.segment(seg * n, n) += sign * derivative_row(n, d, tau);
  };
  for (int d = 0; d < s; ++d) {
    if (d > 0 && p.head_free[d - 1]) continue;
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(N);
    add(0, d, 0.0, 1.0, row);
    rows.push_back(row);
    rhs.push_back(d == 0 ? Eigen::RowVector3d(p.q.col(0).transpose())
                         : Eigen::RowVector3d(p.head.col(d - 1).transpose()));
  }
  for (int j = 1; j < M; ++j) {
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(N);
    add(j - 1, 0, p.T(j - 1), 1.0, row);
    rows.push_back(row);
    rhs.push_back(p.q.col(j).transpose());
    for (int d = 0; d < s; ++d) {
      Eigen::RowVectorXd c = Eigen::RowVectorXd::Zero(N);
      add(j - 1, d, p.T(j - 1), 1.0, c);
      add(j, d, 0.0, -1.0, c);
      rows.push_back(c);
      rhs.push_back(Eigen::RowVector3d::Zero());
    }
  }
  for (int d = 0; d < s; ++d) {
    if (d > 0 && p.tail_free[d - 1]) continue;
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(N);
    add(M - 1, d, p.T(M - 1), 1.0, row);
    rows.push_back(row);
    rhs.push_back(d == 0 ? Eigen::RowVector3d(p.q.col(M).transpose())
                         : Eigen::RowVector3d(p.tail.col(d - 1).transpose()));
  }
  const int E = static_cast<int>(rows.size());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(N + E, N + E);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(N + E, 3);
  for (int i = 0; i < M; ++i) K.block(i * n, i * n, n, n) = 2.0 * cost_matrix(n, s, p.T(i));
  for (int e = 0; e < E; ++e) {
    K.block(N + e, 0, 1, N) = rows[e];
    K.block(0, N + e, N, 1) = rows[e].transpose();
    b.row(N + e) = rhs[e];
  }
  return K.fullPivLu().solve(b).topRows(N);
}

// Richter, Bry & Roy's closed form (theory.md F.3): knot derivatives d = [d_F; d_P], the interior
// derivatives 1..s−1 free, d_P* = −R_PP⁻¹ R_FPᵀ d_F with R = Mᵀ A⁻ᵀ Q A⁻¹ M; c_i = A_i⁻¹ d_i.
Eigen::MatrixXd richter_solve(const Problem& p) {
  const int s = p.s, n = 2 * s, M = p.M(), K = M + 1;
  // Knot-derivative index: knot k, derivative d → k·s + d. Fixed: all of knots 0 and M, the
  // positions of interior knots. Free: interior derivatives 1..s−1.
  std::vector<int> fixed, free_;
  for (int k = 0; k < K; ++k)
    for (int d = 0; d < s; ++d) ((k == 0 || k == M || d == 0) ? fixed : free_).push_back(k * s + d);
  Eigen::MatrixXd Sel = Eigen::MatrixXd::Zero(n * M, s * K);  // d_segments = Sel d_knots
  for (int i = 0; i < M; ++i)
    for (int d = 0; d < s; ++d) {
      Sel(i * n + d, i * s + d) = 1.0;
      Sel(i * n + s + d, (i + 1) * s + d) = 1.0;
    }
  Eigen::MatrixXd Ainv = Eigen::MatrixXd::Zero(n * M, n * M);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n * M, n * M);
  for (int i = 0; i < M; ++i) {
    Eigen::MatrixXd A(n, n);
    for (int d = 0; d < s; ++d) {
      A.row(d) = derivative_row(n, d, 0.0);
      A.row(s + d) = derivative_row(n, d, p.T(i));
    }
    Ainv.block(i * n, i * n, n, n) = A.inverse();
    Q.block(i * n, i * n, n, n) = cost_matrix(n, s, p.T(i));
  }
  Eigen::MatrixXd R = Sel.transpose() * Ainv.transpose() * Q * Ainv * Sel;
  Eigen::MatrixXd C(n * M, 3);
  const int nf = static_cast<int>(fixed.size()), np = static_cast<int>(free_.size());
  for (int a = 0; a < 3; ++a) {
    Eigen::VectorXd dF(nf);
    for (int idx = 0; idx < nf; ++idx) {
      const int k = fixed[idx] / s, d = fixed[idx] % s;
      if (d == 0)
        dF(idx) = p.q(a, k);
      else
        dF(idx) = k == 0 ? p.head(a, d - 1) : p.tail(a, d - 1);
    }
    Eigen::MatrixXd RPP(np, np), RFP(nf, np);
    for (int i = 0; i < np; ++i)
      for (int j = 0; j < np; ++j) RPP(i, j) = R(free_[i], free_[j]);
    for (int i = 0; i < nf; ++i)
      for (int j = 0; j < np; ++j) RFP(i, j) = R(fixed[i], free_[j]);
    Eigen::VectorXd dP =
        np > 0 ? Eigen::VectorXd(-RPP.ldlt().solve(RFP.transpose() * dF)) : Eigen::VectorXd();
    Eigen::VectorXd d(s * K);
    for (int i = 0; i < nf; ++i) d(fixed[i]) = dF(i);
    for (int i = 0; i < np; ++i) d(free_[i]) = dP(i);
    C.col(a) = Ainv * Sel * d;
  }
  return C;
}

Eigen::MatrixXd coefficients_of(const PiecewisePolynomial& pp) {
  return Eigen::MatrixXd(pp.coefficients());
}

struct BenchFile {
  Eigen::Matrix3Xd q;
  Vector T;
};

BenchFile read_bench(int K) {
  // The shared data sit beside the main checkout (TRACKMPC_SHARED_DIR) or, from a worktree under
  // /work/wt/<name>, two levels up.
  const std::string name = "/bench/traj/waypoints_K" + std::to_string(K) + ".csv";
  std::string path = std::string(TRACKMPC_SHARED_DIR) + name;
  if (!std::ifstream(path).good()) path = std::string(TRACKMPC_SOURCE_DIR) + "/../../shared" + name;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::vector<Eigen::Vector3d> w;
  std::vector<double> T;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string tag, field;
    std::getline(ss, tag, ',');
    std::vector<double> v;
    while (std::getline(ss, field, ',')) v.push_back(std::stod(field));
    if (tag == "w") {
      EXPECT_EQ(static_cast<std::size_t>(v[0]), w.size());
      w.emplace_back(v[1], v[2], v[3]);
    } else if (tag == "T") {
      EXPECT_EQ(static_cast<std::size_t>(v[0]), T.size());
      T.push_back(v[1]);
    }
  }
  BenchFile b;
  b.q.resize(3, static_cast<Index>(w.size()));
  for (std::size_t i = 0; i < w.size(); ++i) b.q.col(static_cast<Index>(i)) = w[i];
  b.T = Eigen::Map<Vector>(T.data(), static_cast<Index>(T.size()));
  return b;
}

}  // namespace

TEST(PolyWaypoints, G11SingleSegmentMinimumJerk) {
  // Rest-to-rest 0 → 1 in T = 1: c = (0,0,0,10,−15,6), J = 720 (theory.md G11).
  Eigen::Matrix<double, 1, Eigen::Dynamic> q(1, 2);
  q << 0.0, 1.0;
  WaypointSolver1 solver(3, 1);
  ASSERT_EQ(solver.solve(q, Vector::Ones(1)), Status::Ok);
  const Vector c = solver.trajectory().coefficients();
  Vector expected(6);
  expected << 0, 0, 0, 10, -15, 6;
  EXPECT_LT((c - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(solver.energy(), 720.0, 1e-9);
  EXPECT_NEAR(solver.trajectory().energy(3), 720.0, 1e-9);
  // Numerical ∫ j² by composite Simpson as an independent check of the closed form.
  const int n = 2000;
  double integral = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) / n;
    const double w = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    integral += w * std::pow(solver.trajectory().evaluate(t, 3)(0), 2);
  }
  EXPECT_NEAR(integral / (3.0 * n), 720.0, 1e-6);
}

TEST(PolyWaypoints, G11SingleSegmentMinimumSnap) {
  Eigen::Matrix<double, 1, Eigen::Dynamic> q(1, 2);
  q << 0.0, 1.0;
  WaypointSolver1 solver(4, 1);
  ASSERT_EQ(solver.solve(q, Vector::Ones(1)), Status::Ok);
  const Vector c = solver.trajectory().coefficients();
  EXPECT_LT(c.head(4).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(c(4), 35.0, 1e-10);
  EXPECT_NEAR(c(5), -84.0, 1e-10);
  EXPECT_NEAR(c(6), 70.0, 1e-10);
  EXPECT_NEAR(c(7), -20.0, 1e-10);
  EXPECT_NEAR(solver.energy(), 100800.0, 1e-7);
  // The same problem through the 3-D solver on every axis.
  Eigen::Matrix3Xd q3(3, 2);
  q3 << 0, 1, 0, 1, 0, 1;
  WaypointSolver s3(4, 1);
  ASSERT_EQ(s3.solve(q3, Vector::Ones(1)), Status::Ok);
  EXPECT_NEAR(s3.energy(), 3 * 100800.0, 1e-6);
}

TEST(PolyWaypoints, JerkEnergyClosedFormOfTheory) {
  // theory.md F.4: 36c3²T + 144c3c4T² + 192c4²T³ + 240c3c5T³ + 720c4c5T⁴ + 720c5²T⁵ = cᵀQc.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0), ut(0.2, 2.0);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix<double, 6, 1> c;
    for (int k = 0; k < 6; ++k) c(k) = u(rng);
    const double T = ut(rng);
    const double closed = 36 * c(3) * c(3) * T + 144 * c(3) * c(4) * T * T +
                          192 * c(4) * c(4) * std::pow(T, 3) + 240 * c(3) * c(5) * std::pow(T, 3) +
                          720 * c(4) * c(5) * std::pow(T, 4) + 720 * c(5) * c(5) * std::pow(T, 5);
    PiecewisePolynomial1 pp(Vector::Constant(1, T), c);
    EXPECT_NEAR(pp.energy(3), closed, 1e-10 * (1.0 + std::abs(closed)));
  }
}

TEST(PolyWaypoints, MincoEqualsRichterEqualsKkt) {
  std::mt19937_64 rng(2024);
  for (int s : {2, 3, 4}) {
    for (int trial = 0; trial < 10; ++trial) {
      const int M = 1 + trial % 6;
      Problem p = random_problem(rng, s, M);
      WaypointSolver solver(s, M);
      ASSERT_EQ(solver.solve(p.q, p.T, p.head, p.tail), Status::Ok);
      const Eigen::MatrixXd c = coefficients_of(solver.trajectory());
      const Eigen::MatrixXd ck = kkt_solve(p);
      const Eigen::MatrixXd cr = richter_solve(p);
      const double scale = 1.0 + ck.cwiseAbs().maxCoeff();
      EXPECT_LT((c - ck).cwiseAbs().maxCoeff(), 1e-9 * scale) << "s=" << s << " M=" << M;
      EXPECT_LT((c - cr).cwiseAbs().maxCoeff(), 1e-9 * scale) << "s=" << s << " M=" << M;
      PiecewisePolynomial pk(p.T, ck);
      const double J = solver.energy();
      EXPECT_NEAR(J, pk.energy(s), 1e-9 * J);
      EXPECT_NEAR(J, solver.trajectory().energy(s), 1e-9 * J);
      // The optimum is C^(2s−2) at interior waypoints (F.4) though only C^(s−1) was imposed in
      // the KKT solve; derivative 2s−1 jumps in general.
      for (int j = 1; j < M; ++j) {
        const double t = solver.trajectory().start_time(j);
        for (int d = 0; d <= 2 * s - 2; ++d) {
          const Eigen::Vector3d left = solver.trajectory().evaluate_segment(j - 1, p.T(j - 1), d);
          const Eigen::Vector3d right = solver.trajectory().evaluate(t, d);
          EXPECT_LT((left - right).norm(), 1e-8 * (1.0 + left.norm()));
        }
      }
    }
  }
}

TEST(PolyWaypoints, FreeEndDerivativesGiveNaturalConditions) {
  std::mt19937_64 rng(99);
  for (int s : {2, 3, 4}) {
    for (int trial = 0; trial < 8; ++trial) {
      // M + 1 >= s waypoints: with fewer, and every end derivative free, a polynomial of degree
      // < s through the waypoints has zero cost and the minimiser is not unique.
      const int M = s - 1 + trial % 4;
      Problem p = random_problem(rng, s, M);
      // A mix: trial 0 all free at both ends; otherwise random masks.
      for (int d = 0; d < s - 1; ++d) {
        p.head_free[d] = trial == 0 || ((rng() >> 7) & 1u);
        p.tail_free[d] = trial == 0 || ((rng() >> 9) & 1u);
      }
      SCOPED_TRACE("s=" + std::to_string(s) + " trial=" + std::to_string(trial));
      WaypointSolver solver(s, M, p.head_free, p.tail_free);
      ASSERT_EQ(solver.solve(p.q, p.T, p.head, p.tail), Status::Ok);
      const Eigen::MatrixXd c = coefficients_of(solver.trajectory());
      const Eigen::MatrixXd ck = kkt_solve(p);  // free derivatives simply unconstrained
      EXPECT_LT((c - ck).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + ck.cwiseAbs().maxCoeff()));
      const auto& tr = solver.trajectory();
      for (int m = 1; m < s; ++m) {
        if (p.head_free[m - 1]) {
          EXPECT_LT(tr.evaluate(0.0, 2 * s - 1 - m).norm(), 1e-7) << "head, m=" << m;
        } else {
          EXPECT_LT((tr.evaluate(0.0, m) - p.head.col(m - 1)).norm(), 1e-9);
        }
        if (p.tail_free[m - 1]) {
          EXPECT_LT(tr.evaluate(tr.total_duration(), 2 * s - 1 - m).norm(), 1e-7) << "tail";
        }
      }
      // Freeing derivatives can only lower the optimal energy.
      WaypointSolver fixed(s, M);
      ASSERT_EQ(fixed.solve(p.q, p.T, p.head, p.tail), Status::Ok);
      EXPECT_LE(solver.energy(), fixed.energy() * (1 + 1e-12));
    }
  }
}

TEST(PolyWaypoints, BenchEnergiesOfTheReadme) {
  // bench/README.md section 2: rest at both ends, interior waypoints position only.
  const struct {
    int K;
    double jerk, snap;
  } cases[] = {{10, 1575.7295888, 27137.8934523},
               {100, 17531.3545004, 172507.18454},
               {1000, 226749.167571, 2335985.88704}};
  for (const auto& cs : cases) {
    const BenchFile b = read_bench(cs.K);
    ASSERT_EQ(b.q.cols(), cs.K);
    ASSERT_EQ(b.T.size(), cs.K - 1);
    for (int s : {3, 4}) {
      WaypointSolver solver(s, cs.K - 1);
      ASSERT_EQ(solver.solve(b.q, b.T), Status::Ok);
      const double expected = s == 3 ? cs.jerk : cs.snap;
      // The README prints 12 significant digits: 1e−9 relative is at its last digit.
      EXPECT_NEAR(solver.energy() / expected, 1.0, 1e-9) << "K=" << cs.K << " s=" << s;
      EXPECT_NEAR(solver.trajectory().energy(s) / expected, 1.0, 1e-9);
      // Interpolation and rest conditions hold.
      const auto& tr = solver.trajectory();
      for (int j = 0; j < cs.K; ++j) {
        EXPECT_LT((tr.evaluate(tr.start_time(j)) - b.q.col(j)).norm(), 1e-9);
      }
      for (int d = 1; d < s; ++d) {
        EXPECT_LT(tr.evaluate(0.0, d).norm(), 1e-9);
        EXPECT_LT(tr.evaluate(tr.total_duration(), d).norm(), 1e-7);
      }
    }
  }
}

TEST(PolyWaypoints, AdjointGradientMatchesFiniteDifferences) {
  std::mt19937_64 rng(5);
  for (int s : {2, 3, 4}) {
    for (int trial = 0; trial < 6; ++trial) {
      const int M = 1 + trial;
      Problem p = random_problem(rng, s, M);
      if (trial % 2) {
        for (int d = 0; d < s - 1; ++d) p.tail_free[d] = true;  // gradients with free ends too
      }
      SCOPED_TRACE("s=" + std::to_string(s) + " trial=" + std::to_string(trial));
      WaypointSolver solver(s, M, p.head_free, p.tail_free);
      ASSERT_EQ(solver.solve(p.q, p.T, p.head, p.tail), Status::Ok);
      Vector gT(M);
      Eigen::Matrix3Xd gq(3, M + 1);
      ASSERT_EQ(solver.gradient(gT, gq), Status::Ok);
      auto J = [&](const Eigen::Matrix3Xd& q, const Vector& T) {
        WaypointSolver w(s, M, p.head_free, p.tail_free);
        EXPECT_EQ(w.solve(q, T, p.head, p.tail), Status::Ok);
        return w.energy();
      };
      // Five-point central differences; J reaches 1e6 here, so h is not too small.
      const double h = 1e-4, J0 = solver.energy();
      auto fd5 = [&](auto&& J_of) {
        return (-J_of(2 * h) + 8 * J_of(h) - 8 * J_of(-h) + J_of(-2 * h)) / (12 * h);
      };
      for (int i = 0; i < M; ++i) {
        const double fd = fd5([&](double dt) {
          Vector Tp = p.T;
          Tp(i) += dt;
          return J(p.q, Tp);
        });
        EXPECT_NEAR(gT(i), fd, 1e-6 * std::abs(fd) + 1e-10 * J0) << "i=" << i;
      }
      for (int j = 0; j <= M; ++j)
        for (int a = 0; a < 3; ++a) {
          const double fd = fd5([&](double dq) {
            Eigen::Matrix3Xd qp = p.q;
            qp(a, j) += dq;
            return J(qp, p.T);
          });
          EXPECT_NEAR(gq(a, j), fd, 1e-6 * std::abs(fd) + 1e-10 * J0);
        }
    }
  }
}

TEST(PolyWaypoints, SolveEvaluateAndGradientDoNotAllocate) {
  std::mt19937_64 rng(11);
  Problem p = random_problem(rng, 4, 20);
  WaypointSolver solver(4, 20);
  Vector gT(20);
  Eigen::Matrix3Xd gq(3, 21);
  double sink = 0.0;
  {
    test::AllocationCounter counter;
    for (int rep = 0; rep < 50; ++rep) {
      p.T(rep % 20) = 0.5 + 0.01 * rep;
      EXPECT_EQ(solver.solve(p.q, p.T), Status::Ok);
      EXPECT_EQ(solver.solve(p.q, p.T, p.head, p.tail), Status::Ok);
      sink += solver.energy();
      EXPECT_EQ(solver.gradient(gT, gq), Status::Ok);
      const auto& tr = solver.trajectory();
      for (int k = 0; k < 100; ++k) {
        const double t = tr.total_duration() * k / 99.0;
        for (int d = 0; d <= 4; ++d) sink += tr.evaluate(t, d).sum();
        sink += tr.segment_index(t);
      }
    }
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(PolyWaypoints, RealTimeSolveRejectsBadInputWithAStatus) {
  WaypointSolver solver(3, 2);
  Eigen::Matrix3Xd q = Eigen::Matrix3Xd::Random(3, 3);
  Vector T = Vector::Ones(2);
  EXPECT_EQ(solver.solve(q, T), Status::Ok);
  Vector bad = T;
  bad(1) = 0.0;
  EXPECT_EQ(solver.solve(q, bad), Status::InvalidInput);
  bad(1) = -1.0;
  EXPECT_EQ(solver.solve(q, bad), Status::InvalidInput);
  bad(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver.solve(q, bad), Status::InvalidInput);
  Eigen::Matrix3Xd qn = q;
  qn(2, 1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(solver.solve(qn, T), Status::InvalidInput);
  EXPECT_EQ(solver.solve(Eigen::Matrix3Xd::Zero(3, 4), T), Status::InvalidInput);
  EXPECT_EQ(solver.solve(q, Vector::Ones(3)), Status::InvalidInput);
  Vector gT(2);
  Eigen::Matrix3Xd gq(3, 3);
  EXPECT_EQ(solver.gradient(gT, gq), Status::NotSetUp);  // the last solve failed
  ASSERT_EQ(solver.solve(q, T), Status::Ok);
  Vector gT_wrong(3);
  EXPECT_EQ(solver.gradient(gT_wrong, gq), Status::InvalidInput);
}

// Issue 16: finite waypoints whose trajectory overflows (a waypoint at 1e300: finite coefficients,
// ‖p⁽ˢ⁾‖² and ‖a + g‖ inf) are a NumericalFailure, not an Ok with an inf energy; the set-up
// convenience throws NumericalError.
TEST(PolyWaypoints, OverflowingSolutionIsANumericalFailure) {
  WaypointSolver solver(4, 2);
  Eigen::Matrix3Xd q = Eigen::Matrix3Xd::Zero(3, 3);
  q(0, 1) = 1e300;
  const Vector T = Vector::Constant(2, 2.0);
  EXPECT_EQ(solver.solve(q, T), Status::NumericalFailure);
  Vector gT(2);
  Eigen::Matrix3Xd gq(3, 3);
  EXPECT_EQ(solver.gradient(gT, gq), Status::NotSetUp);
  q(0, 1) = 1e3;
  EXPECT_EQ(solver.solve(q, T), Status::Ok);
  EXPECT_TRUE(std::isfinite(solver.energy()));
  Matrix pts = Matrix::Zero(3, 3);
  pts(1, 0) = 1e300;
  EXPECT_THROW(minimum_derivative_trajectory(pts, T, 4), NumericalError);
}

// Issue 16: trajectory() and energy() before solve() returned zeros silently. Unsolved (before
// the first solve and after a failed one): solved() false, NaN energy and NaN evaluations.
TEST(PolyWaypoints, UnsolvedSolverIsNaNNotZero) {
  WaypointSolver solver(3, 2);
  auto expect_unsolved = [&](const char* what) {
    EXPECT_FALSE(solver.solved()) << what;
    EXPECT_TRUE(std::isnan(solver.energy())) << what;
    EXPECT_TRUE(solver.trajectory().evaluate(0.5, 0).array().isNaN().all()) << what;
    EXPECT_TRUE(solver.trajectory().evaluate(0.5, 1).array().isNaN().all()) << what;
  };
  expect_unsolved("before solve()");
  Eigen::Matrix3Xd q = Eigen::Matrix3Xd::Zero(3, 3);
  q(0, 1) = 1.0;
  const Vector T = Vector::Ones(2);
  ASSERT_EQ(solver.solve(q, T), Status::Ok);
  EXPECT_TRUE(solver.solved());
  EXPECT_TRUE(std::isfinite(solver.energy()));
  EXPECT_NEAR(solver.trajectory().evaluate(1.0, 0)(0), 1.0, 1e-12);
  Vector bad = T;
  bad(0) = -1.0;
  EXPECT_EQ(solver.solve(q, bad), Status::InvalidInput);
  expect_unsolved("after a failed solve()");
}

TEST(PolyWaypoints, SetUpRejectsBadInputWithClearErrors) {
  auto expect_error = [](auto&& fn, const std::string& arg, const std::string& text) {
    try {
      fn();
      ADD_FAILURE() << "no exception for " << arg;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), arg);
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  Matrix w(3, 3);
  w << 0, 0, 0, 1, 0, 0, 1, 1, 0;
  Vector T = Vector::Ones(2);
  expect_error([&] { WaypointSolver(0, 2); }, "order", "expected s >= 1");
  expect_error([&] { WaypointSolver(3, 0); }, "num_segments", "at least 1 segment");
  expect_error([&] { WaypointSolver(3, 2, {true}); }, "head_free", "expected 2 flags");
  expect_error([&] { minimum_derivative_trajectory(w.topRows(1), Vector(), 3); }, "waypoints",
               "at least 2 waypoints");
  expect_error([&] { minimum_derivative_trajectory(w, T, 0); }, "order", "s >= 1");
  Vector Tneg = T;
  Tneg(0) = -0.5;
  expect_error([&] { minimum_derivative_trajectory(w, Tneg, 3); }, "durations", "> 0");
  Vector Tzero = T;
  Tzero(1) = 0.0;
  expect_error([&] { minimum_derivative_trajectory(w, Tzero, 3); }, "durations", "> 0");
  Matrix wn = w;
  wn(1, 2) = std::numeric_limits<double>::quiet_NaN();
  expect_error([&] { minimum_derivative_trajectory(wn, T, 3); }, "waypoints", "finite");
  expect_error([&] { minimum_derivative_trajectory(w, Vector::Ones(3), 3); }, "durations",
               "expected 2 durations");
  expect_error([&] { minimum_derivative_trajectory(w.leftCols(2), T, 3); }, "waypoints", "Kx3");
  expect_error([&] { PiecewisePolynomial(3, Vector::Zero(2)); }, "durations", "> 0");
  expect_error([&] { PiecewisePolynomial(Vector::Ones(2), Matrix::Zero(7, 3)); }, "coefficients",
               "M*(degree+1) rows");
  PiecewisePolynomial ok = minimum_derivative_trajectory(w, T, 3);
  expect_error([&] { ok.scale_time(0.0); }, "k", "");
  expect_error([&] { minimum_derivative_trajectory_1d(Vector::Ones(1), Vector(), 3); }, "waypoints",
               "at least 2");
}

TEST(PolyWaypoints, PiecewisePolynomialEvaluationAndScaling) {
  std::mt19937_64 rng(3);
  Problem p = random_problem(rng, 4, 5);
  WaypointSolver solver(4, 5);
  ASSERT_EQ(solver.solve(p.q, p.T), Status::Ok);
  PiecewisePolynomial pp = solver.trajectory();
  EXPECT_EQ(pp.num_segments(), 5);
  EXPECT_EQ(pp.degree(), 7);
  EXPECT_NEAR(pp.total_duration(), p.T.sum(), 1e-14);
  EXPECT_EQ(pp.segment_index(-1.0), 0);
  EXPECT_EQ(pp.segment_index(pp.start_time(3)), 3);
  EXPECT_EQ(pp.segment_index(pp.start_time(3) - 1e-12), 2);
  EXPECT_EQ(pp.segment_index(1e9), 4);
  EXPECT_LT((pp.evaluate(1e9) - p.q.col(5)).norm(), 1e-9);  // clamped
  EXPECT_EQ(pp.evaluate(0.3, 8).norm(), 0.0);               // above the degree
  // Derivatives against central differences of the next lower derivative.
  for (int k = 1; k < 50; ++k) {
    const double t = pp.total_duration() * k / 50.0 + 1e-3;
    for (int d = 1; d <= 4; ++d) {
      const double h = 1e-5;
      const Eigen::Vector3d fd = (pp.evaluate(t + h, d - 1) - pp.evaluate(t - h, d - 1)) / (2 * h);
      EXPECT_LT((fd - pp.evaluate(t, d)).norm(), 1e-5 * (1 + fd.norm()));
    }
  }
  // T → kT divides the d-th derivative by k^d and multiplies the energy by k^(1−2s).
  PiecewisePolynomial scaled = pp;
  const double k = 1.7;
  scaled.scale_time(k);
  EXPECT_NEAR(scaled.total_duration(), k * pp.total_duration(), 1e-12);
  for (int i = 0; i < 20; ++i) {
    const double t = pp.total_duration() * i / 19.0;
    for (int d = 0; d <= 4; ++d) {
      const Eigen::Vector3d a = scaled.evaluate(k * t, d) * std::pow(k, d);
      EXPECT_LT((a - pp.evaluate(t, d)).norm(), 1e-9 * (1 + a.norm()));
    }
  }
  EXPECT_NEAR(scaled.energy(4), pp.energy(4) * std::pow(k, -7), 1e-9 * pp.energy(4));
  (void)factorial;
}

// The waypoint benchmark (../shared/bench/README.md §2, seed 42: w0 = 0, w_i = w_{i−1} +
// U[−2,2]³, then T_j ~ U[0.5,1.5]; rest at both ends) replayed for K = 10 and 100: the
// energies equal the README's (10 significant digits) and, to 1e-12 relative, those of the
// implementation before issue 18's set-up changes (compile-time factorial table, fixed-size
// weights and powers), recorded with it; a reused solver gives the same as a new one.
TEST(PolyWaypoints, BenchmarkEnergiesUnchanged) {
  struct Case {
    int K, s;
    double readme, recorded;
  };
  const Case cases[] = {{10, 3, 1575.7295888, 1575.7295888040935},
                        {10, 4, 27137.8934523, 27137.893452325428},
                        {100, 3, 17531.3545004, 17531.354500426554},
                        {100, 4, 172507.184540, 172507.18454008654}};
  for (const Case& c : cases) {
    std::mt19937_64 rng(42);
    auto u = [&](double lo, double hi) {
      return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
    };
    Eigen::Matrix3Xd q(3, c.K);
    q.col(0).setZero();
    for (int i = 1; i < c.K; ++i)
      for (int k = 0; k < 3; ++k) q(k, i) = q(k, i - 1) + u(-2, 2);
    Vector T(c.K - 1);
    for (int i = 0; i < c.K - 1; ++i) T(i) = u(0.5, 1.5);
    WaypointSolver reused(c.s, c.K - 1);
    for (int rep = 0; rep < 2; ++rep) {
      ASSERT_EQ(reused.solve(q, T), Status::Ok);
      EXPECT_NEAR(reused.energy(), c.recorded, 1e-12 * c.recorded) << "K " << c.K << " s " << c.s;
    }
    EXPECT_NEAR(reused.energy(), c.readme, 5e-11 * c.readme) << "K " << c.K << " s " << c.s;
    WaypointSolver fresh(c.s, c.K - 1);
    ASSERT_EQ(fresh.solve(q, T), Status::Ok);
    EXPECT_EQ(fresh.energy(), reused.energy());
  }
}
