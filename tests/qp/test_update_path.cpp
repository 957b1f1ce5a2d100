#include <gtest/gtest.h>

#include "qp_test_util.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"

namespace trackmpc::qp {
namespace {

using test::Rng;

// The condensed Hessian and rows by the definition, H = Σ_k Γ_kᵀQ_kΓ_k + E_kᵀS_kΓ_k +
// Γ_kᵀS_kᵀE_k + E_kᵀR_kE_k with Γ_{k+1} = A_kΓ_k + B_kE_k (full-width products, independent of
// the column-block recursion of the Condenser).
void condense_by_definition(const OcpQp& ocp, Matrix& H, Matrix& gamma_N) {
  const std::size_t n_stages = ocp.dims.size();
  std::vector<Index> off(n_stages + 1, 0);
  for (std::size_t k = 0; k < n_stages; ++k) off[k + 1] = off[k] + ocp.dims[k].nu;
  const Index nz = off[n_stages];
  Matrix G = Matrix::Zero(ocp.dims[0].nx, nz);
  H = Matrix::Zero(nz, nz);
  for (std::size_t k = 0; k < n_stages; ++k) {
    const Index nu = ocp.dims[k].nu;
    Matrix Ek = Matrix::Zero(nu, nz);
    Ek.middleCols(off[k], nu).setIdentity();
    H += G.transpose() * ocp.Q[k] * G + Ek.transpose() * ocp.S[k] * G +
         G.transpose() * ocp.S[k].transpose() * Ek + Ek.transpose() * ocp.R[k] * Ek;
    if (k + 1 < n_stages) G = (ocp.A[k] * G + ocp.B[k] * Ek).eval();
  }
  gamma_N = G;
}

double rel(const Matrix& a, const Matrix& b) {
  return (a - b).lpNorm<Eigen::Infinity>() / (1.0 + b.lpNorm<Eigen::Infinity>());
}

// The column-block recursion gives the Hessian and the prediction matrices of the definition,
// with variable stage dimensions and cross weights S_k.
TEST(CondenserUpdate, HessianByRecursionEqualsTheDefinition) {
  Rng rng(71);
  for (int trial = 0; trial < 100; ++trial) {
    test::RandomOcp ro = test::random_ocp(rng, rng.integer(1, 12), 5, 3, true);
    DenseQp dense;
    Condenser c(ro.qp, dense);
    Matrix H, gN;
    condense_by_definition(ro.qp, H, gN);
    EXPECT_LE(rel(dense.H, H), 1e-12) << "trial " << trial;
    EXPECT_EQ(dense.H, dense.H.transpose()) << "trial " << trial;
    EXPECT_LE(rel(c.prediction_matrix(ro.qp.horizon()), gN), 1e-12) << "trial " << trial;
  }
}

// Solves `dense` with a fresh solver and with `updated`, which must agree.
void expect_same_solution(const DenseQp& fresh_dense, DenseActiveSetSolver& updated,
                          const DenseQp& dense, int trial) {
  DenseActiveSetSolver fresh(fresh_dense);
  ASSERT_EQ(fresh.solve(fresh_dense), Status::Optimal) << "trial " << trial;
  ASSERT_EQ(updated.solve(dense), Status::Optimal) << "trial " << trial;
  EXPECT_LE((updated.solution().z - fresh.solution().z).lpNorm<Eigen::Infinity>(),
            1e-9 * (1.0 + fresh.solution().z.lpNorm<Eigen::Infinity>()))
      << "trial " << trial;
  EXPECT_LE(test::kkt_residuals(dense, updated.solution()).worst(), 1e-8) << "trial " << trial;
}

// Update path: new weights (update_weights) or new model data (update_matrices) and the
// solver's update_matrices() give the dense QP and the solution of a fresh set-up.
TEST(CondenserUpdate, UpdateThenSolveEqualsFreshSetUpThenSolve) {
  Rng rng(72);
  int compared = 0;
  for (int trial = 0; trial < 80; ++trial) {
    test::RandomOcp ro = test::random_ocp(rng, rng.integer(1, 10), 4, 3, true);
    OcpQp& ocp = ro.qp;
    DenseQp dense;
    Condenser c(ocp, dense);
    DenseActiveSetSolver solver(dense);
    if (solver.solve(dense) != Status::Optimal) continue;  // hot start for the updated solves
    const bool model = trial % 2 == 1;
    for (std::size_t k = 0; k < ocp.dims.size(); ++k) {
      ocp.Q[k] *= 1.5;
      ocp.R[k] += 0.25 * Matrix::Identity(ocp.dims[k].nu, ocp.dims[k].nu);
      if (model && k + 1 < ocp.dims.size()) {
        ocp.A[k] *= 0.9;
        ocp.B[k] += 0.1 * rng.matrix(ocp.B[k].rows(), ocp.B[k].cols());
      }
      if (model) ocp.D[k] *= -1.0;
      ocp.u_lb[k].array() -= 0.05;  // bounds change too (per-sample data)
    }
    if (model) {
      c.update_matrices(ocp, dense);
    } else {
      c.update_weights(ocp, dense);
    }
    solver.update_matrices(dense);
    DenseQp fresh_dense;
    Condenser fresh(ocp, fresh_dense);
    EXPECT_LE(rel(dense.H, fresh_dense.H), 1e-14) << "trial " << trial;
    EXPECT_LE(rel(dense.C, fresh_dense.C), 1e-14) << "trial " << trial;
    EXPECT_LE(rel(dense.g, fresh_dense.g), 1e-14) << "trial " << trial;
    EXPECT_EQ(dense.z_lb, fresh_dense.z_lb) << "trial " << trial;
    EXPECT_EQ(dense.c_lb, fresh_dense.c_lb) << "trial " << trial;
    DenseActiveSetSolver probe(fresh_dense);
    if (probe.solve(fresh_dense) != Status::Optimal) continue;  // the changed QP may be infeasible
    expect_same_solution(fresh_dense, solver, dense, trial);
    ++compared;
  }
  EXPECT_GT(compared, 30);
}

// The update path keeps the layout of set-up: other stage dimensions are a DimensionError
// naming "ocp".
TEST(CondenserUpdate, RejectsOtherDimensions) {
  Rng rng(73);
  test::RandomOcp a = test::random_ocp(rng, 4, 3, 2, true);
  DenseQp dense;
  Condenser c(a.qp, dense);
  OcpQp other = a.qp;
  other.dims.pop_back();
  EXPECT_THROW(c.update_weights(other, dense), DimensionError);
  std::vector<StageDims> dims = a.qp.dims;
  dims[1].nu += 1;
  OcpQp wider(dims);
  EXPECT_THROW(c.update_matrices(wider, dense), DimensionError);
  DenseQp wrong;
  EXPECT_THROW(c.update_matrices(a.qp, wrong), DimensionError);
}

}  // namespace
}  // namespace trackmpc::qp
