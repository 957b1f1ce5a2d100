// Set computations of the seed's double-integrator example (theory.md B.4): LP solves, terminal
// set, invariant set for tracking, and the exact 2-D projection of the feasible (x0, u) set of
// the N-step MPC (N = 3 and 10: 8 and 22 variables), i.e. the feasible sets X_N(r) of Fig. 1.
// Google Benchmark; set-up work, so times are per call in µs/ms.
#include <benchmark/benchmark.h>

#include "trackmpc/sets.hpp"

using namespace trackmpc;
using namespace trackmpc::sets;

namespace {

struct Example {
  Matrix A{2, 2}, B{2, 2}, K{2, 2};
  Polyhedron Z;
  Example() {
    A << 1, 1, 0, 1;
    B << 0, 0.5, 1, 0.5;
    K << -0.0037158240, -0.5849985932, -0.5919207731, -0.8844200697;  // theory.md B.2
    Vector lo(4), hi(4);
    lo << -5, -5, -0.3, -0.3;
    hi << 5, 5, 0.3, 0.3;
    Z = Polyhedron::box(lo, hi);
  }
  Matrix A_cl() const { return A + B * K; }
  Polyhedron terminal_set(double r) const {
    Matrix M(4, 2);
    M << Matrix::Identity(2, 2), K;
    Vector t(4);
    t << r, 0, 0, 0;
    return maximal_invariant_set(A_cl(), Z.affine_preimage(M, t))
        .set.translate(Eigen::Vector2d(r, 0));
  }
  // {(x0, u_0..u_{N-1}) : (x_k, u_k) ∈ Z, x_N ∈ X_f(r)} with x_k = A^k x0 + Σ A^{k-1-j} B u_j.
  Polyhedron feasible_set(int N, double r) const {
    const Index nv = 2 + 2 * N;
    const Polyhedron Xf = terminal_set(r);
    std::vector<Matrix> rowsH;
    std::vector<Vector> rowsh;
    Matrix Phi = Matrix::Zero(2, nv);  // x_k as a linear map of (x0, u)
    Phi.leftCols(2).setIdentity();
    for (int k = 0; k < N; ++k) {
      Matrix S = Matrix::Zero(4, nv);
      S.topRows(2) = Phi;
      S(2, 2 + 2 * k) = 1;
      S(3, 3 + 2 * k) = 1;
      const Polyhedron Zk = Z.affine_preimage(S, Vector::Zero(4));
      rowsH.push_back(Zk.H());
      rowsh.push_back(Zk.h());
      Matrix next = A * Phi;
      next.middleCols(2 + 2 * k, 2) += B;
      Phi = next;
    }
    const Polyhedron XN = Xf.affine_preimage(Phi, Vector::Zero(2));
    rowsH.push_back(XN.H());
    rowsh.push_back(XN.h());
    Index m = 0;
    for (const Matrix& H : rowsH) m += H.rows();
    Matrix H(m, nv);
    Vector h(m);
    Index o = 0;
    for (size_t k = 0; k < rowsH.size(); ++k) {
      H.middleRows(o, rowsH[k].rows()) = rowsH[k];
      h.segment(o, rowsH[k].rows()) = rowsh[k];
      o += rowsH[k].rows();
    }
    return Polyhedron(H, h);
  }
};

const Example& example() {
  static const Example e;
  return e;
}

void BM_LpSupportWarm(benchmark::State& state) {
  const Polyhedron P = example().feasible_set(10, 4.5);
  LpSolver lp;
  lp.load(P.H(), P.h());
  Vector c = Vector::Zero(P.dim());
  double a = 0;
  for (auto _ : state) {
    c(0) = std::cos(a);
    c(1) = std::sin(a);
    a += 0.7;
    benchmark::DoNotOptimize(lp.maximize(c));
  }
}
BENCHMARK(BM_LpSupportWarm)->Unit(benchmark::kMicrosecond);

void BM_TerminalSet(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(example().terminal_set(4.5));
}
BENCHMARK(BM_TerminalSet)->Unit(benchmark::kMicrosecond);

void BM_InvariantSetForTracking(benchmark::State& state) {
  const Example& e = example();
  Matrix Mtheta(4, 2);
  Mtheta << 1, 0, 0, -0.5, 0, -0.5, 0, 1;
  Matrix KI(2, 4);
  KI << -e.K, Matrix::Identity(2, 2);
  const Matrix L = KI * Mtheta;
  Matrix Aw = Matrix::Zero(4, 4);
  Aw.topLeftCorner(2, 2) = e.A_cl();
  Aw.topRightCorner(2, 2) = e.B * L;
  Aw.bottomRightCorner(2, 2).setIdentity();
  Matrix M1 = Matrix::Zero(4, 4);
  M1.topLeftCorner(2, 2).setIdentity();
  M1.bottomLeftCorner(2, 2) = e.K;
  M1.bottomRightCorner(2, 2) = L;
  Matrix M2 = Matrix::Zero(4, 4);
  M2.rightCols(2) = Mtheta;
  const Polyhedron W = e.Z.affine_preimage(M1, Vector::Zero(4))
                           .intersect(e.Z.scale(0.99).affine_preimage(M2, Vector::Zero(4)));
  for (auto _ : state) benchmark::DoNotOptimize(maximal_invariant_set(Aw, W));
}
BENCHMARK(BM_InvariantSetForTracking)->Unit(benchmark::kMillisecond);

void BM_ProjectFeasibleSet(benchmark::State& state) {
  const Polyhedron P = example().feasible_set(static_cast<int>(state.range(0)), 4.5);
  Index vertices = 0;
  for (auto _ : state) {
    const Polygon poly = P.project_2d(0, 1);
    vertices = poly.num_vertices();
    benchmark::DoNotOptimize(poly);
  }
  state.counters["vars"] = static_cast<double>(P.dim());
  state.counters["rows"] = static_cast<double>(P.num_constraints());
  state.counters["vertices"] = static_cast<double>(vertices);
}
BENCHMARK(BM_ProjectFeasibleSet)->Arg(3)->Arg(10)->Unit(benchmark::kMillisecond);

void BM_RemoveRedundantFeasibleSet(benchmark::State& state) {
  const Polyhedron P = example().feasible_set(10, 4.5);
  for (auto _ : state) benchmark::DoNotOptimize(P.remove_redundant());
}
BENCHMARK(BM_RemoveRedundantFeasibleSet)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
