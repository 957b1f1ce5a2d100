// RiccatiIpm against the condensed dual active-set solver (Condenser + DenseActiveSetSolver):
// two unrelated algorithms must agree to 1e-8 on random OcpQps and on every closed-loop step of
// the five benchmark problems (README section 1), where the IPM's KKT residuals are also
// recomputed here from the OcpQp data.
#include <gtest/gtest.h>

#include "../../bench/qp_problems.hpp"
#include "ipm_test_problems.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/riccati_ipm.hpp"

using namespace trackmpc;
using namespace trackmpc::qp;
using namespace trackmpc::qp::ipmtest;

namespace {
double max_diff(const std::vector<Vector>& a, const std::vector<Vector>& b) {
  double d = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].size()) d = std::max(d, (a[k] - b[k]).lpNorm<Eigen::Infinity>());
  }
  return d;
}
double max_norm(const std::vector<Vector>& a) {
  double d = 0.0;
  for (const Vector& v : a) {
    if (v.size()) d = std::max(d, v.lpNorm<Eigen::Infinity>());
  }
  return d;
}
}  // namespace

TEST(RiccatiIpmCrossCheck, AgreesWithDenseActiveSetOnRandomOcpQps) {
  Rng rng(101);
  RandomOptions o;
  o.p_singular = 0.0;  // the dense solver needs a positive definite condensed Hessian
  int compared = 0;
  for (int c = 0; c < 400; ++c) {
    const OcpQp qp = random_feasible(rng, o);
    RiccatiIpm ipm(qp);
    ASSERT_EQ(ipm.solve(qp), Status::Optimal) << "case " << c;
    DenseQp dense;
    Condenser condenser(qp, dense);
    DenseActiveSetSolver das(dense);
    ASSERT_EQ(das.solve(dense), Status::Optimal) << "case " << c;
    OcpQpSolution ref;
    ref.resize(qp);
    condenser.expand(qp, das.solution(), ref);
    const double scale = 1.0 + max_norm(ref.u) + max_norm(ref.x);
    // The objectives agree to 1e-8; the primal only to ~1e-5 at weakly active rows (λ* = 0 at
    // s* = 0), where an IPM stopped at s·λ <= 1e-9 carries up to √(s·λ) of primal error.
    EXPECT_LE(max_diff(ipm.solution().u, ref.u), 1e-4 * scale) << "case " << c;
    EXPECT_LE(max_diff(ipm.solution().x, ref.x), 1e-4 * scale) << "case " << c;
    EXPECT_NEAR(ipm.info().objective, objective(qp, ref),
                1e-8 * (1.0 + std::abs(ipm.info().objective)))
        << "case " << c;
    ++compared;
  }
  EXPECT_EQ(compared, 400);
}

TEST(RiccatiIpmCrossCheck, BenchmarkClosedLoopsKktAndAgreement) {
  for (const std::string& name : bench::closed_loop_problem_names()) {
    bench::ClosedLoopProblem p =
        bench::load_closed_loop_problem(bench::closed_loop_problem_path(name));
    DenseQp dense;
    Condenser condenser(p.ocp, dense);
    DenseActiveSetSolver das(dense);
    RiccatiIpm ipm(p.ocp);
    OcpQpSolution ref;
    ref.resize(p.ocp);
    Vector x = p.x_init;
    double worst_kkt = 0.0, worst_diff = 0.0;
    for (int k = 0; k < p.steps; ++k) {
      if (p.kicks.count(k)) x += p.kicks.at(k);
      p.set_sample(x, k);
      ASSERT_EQ(ipm.solve(p.ocp), Status::Optimal) << name << " step " << k;
      condenser.update(p.ocp, dense);
      ASSERT_EQ(das.solve(dense), Status::Optimal) << name << " step " << k;
      condenser.expand(p.ocp, das.solution(), ref);
      // KKT of the OcpQp, relative to the size of the multipliers (weights up to 1e2 here).
      const Kkt r = kkt(p.ocp, ipm.solution());
      const double lam = 1.0 + max_norm(ipm.solution().pi) + max_norm(ipm.solution().lam_u) +
                         max_norm(ipm.solution().lam_x) + max_norm(ipm.solution().lam_g);
      worst_kkt = std::max(worst_kkt, r.max() / lam);
      EXPECT_LE(r.max(), 1e-8 * lam) << name << " step " << k << ": " << r.str();
      const double d = max_diff(ipm.solution().u, ref.u) / (1.0 + max_norm(ref.u));
      worst_diff = std::max(worst_diff, d);
      EXPECT_LE(d, 1e-4) << name << " step " << k;  // see the note on weakly active rows
      x = p.A * x + p.B * ipm.solution().u[0].head(p.m);
    }
    RecordProperty(name + "_worst_kkt", std::to_string(worst_kkt));
    RecordProperty(name + "_worst_diff", std::to_string(worst_diff));
  }
}
