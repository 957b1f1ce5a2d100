// The C++ example of docs/qp.md, compiled and run as a test.
#include <gtest/gtest.h>

#include "trackmpc/qp.hpp"

TEST(DenseDocsExample, CondenseSolveExpand) {
  using namespace trackmpc;
  using namespace trackmpc::qp;
  // --- docs/qp.md example begins ---
  const int N = 10;
  std::vector<StageDims> dims(N + 1, StageDims{2, 1, 0});
  dims[N].nu = 0;
  OcpQp ocp(dims);
  for (int k = 0; k < N; ++k) {
    ocp.A[k] << 1, 1, 0, 1;
    ocp.B[k] << 0.5, 1;
    ocp.R[k] << 1;
    ocp.u_lb[k] << -1;
    ocp.u_ub[k] << 1;
  }
  for (int k = 0; k <= N; ++k) ocp.Q[k].setIdentity();
  ocp.x0 << 5, 0;

  DenseQp dense;
  Condenser condenser(ocp, dense);     // set-up: allocates
  DenseActiveSetSolver solver(dense);  // set-up: Cholesky of H, Gram matrix
  OcpQpSolution sol;
  sol.resize(ocp);

  for (int step = 0; step < 20; ++step) {  // real-time loop: no allocation
    condenser.update(ocp, dense);          // new x0 -> new g and bounds
    if (solver.solve(dense) != Status::Optimal) break;
    condenser.expand(ocp, solver.solution(), sol);
    ocp.x0 = sol.x[1];  // plant = model
  }
  // --- docs/qp.md example ends ---
  EXPECT_EQ(solver.info().status, Status::Optimal);
  EXPECT_LT(ocp.x0.norm(), 0.1);
}
