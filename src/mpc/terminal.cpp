#include "trackmpc/mpc/terminal.hpp"

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/progress.hpp"
#include "trackmpc/sets/invariant.hpp"

namespace trackmpc::mpc {

InvariantSetForTracking invariant_set_data(const model::LinearModel& model,
                                           const SteadyStateParametrisation& param,
                                           const Constraints& z, const Matrix& K, double lambda,
                                           const estimation::DisturbanceModel& dist) {
  const Index n = model.n(), m = model.m(), nt = param.n_theta(), nd = param.n_d();
  z.validate(n, m);
  check_shape(K, m, n, "K");
  check_finite(K, "K");
  if (!(lambda > 0.0 && lambda < 1.0)) {
    throw InvalidArgument("lambda",
                          "expected a value in (0, 1) (λ = 1 is not finitely "
                          "determined, theory.md A.2), got " +
                              std::to_string(lambda));
  }
  if (nd > 0) {
    check_size(dist.d_max, nd, "disturbance.d_max");
    for (Index i = 0; i < nd; ++i) {
      if (!(dist.d_max(i) >= 0.0) || !std::isfinite(dist.d_max(i))) {
        throw InvalidArgument("disturbance.d_max", "expected finite bounds >= 0");
      }
    }
  }
  const Matrix& A = model.A();
  const Matrix& B = model.B();
  InvariantSetForTracking out;
  out.K = K;
  out.lambda = lambda;
  out.n = n;
  out.n_theta = nt;
  out.n_d = nd;
  Matrix KI(m, n + m);
  KI << -K, Matrix::Identity(m, m);
  out.L = KI * param.M_theta();
  out.L_d = param.G_u() - K * param.G_x();
  const Index nw = n + nt + nd;
  out.A_w = Matrix::Zero(nw, nw);
  out.A_w.block(0, 0, n, n) = A + B * K;
  out.A_w.block(0, n, n, nt) = B * out.L;
  if (nd > 0) out.A_w.block(0, n + nt, n, nd) = B * out.L_d + dist.Bd;
  out.A_w.block(n, n, nt + nd, nt + nd).setIdentity();

  Matrix Hz;
  Vector hz;
  z.stacked(Hz, hz);
  Matrix Hl;
  Vector hl;
  z.scaled(lambda).stacked(Hl, hl);
  const Index nz = Hz.rows();
  const Matrix Hx = Hz.leftCols(n), Hu = Hz.rightCols(m);
  const Index rows = 2 * nz + 2 * nd;
  Matrix F = Matrix::Zero(rows, nw);
  Vector f(rows);
  // (x, Kx + Lθ + L_d d) ∈ Z
  F.block(0, 0, nz, n) = Hx + Hu * K;
  F.block(0, n, nz, nt) = Hu * out.L;
  if (nd > 0) F.block(0, n + nt, nz, nd) = Hu * out.L_d;
  f.head(nz) = hz;
  // M_θθ + G_d d ∈ λZ (theory.md A.2: the tightening that makes Γ finitely determined)
  F.block(nz, n, nz, nt) = Hl * param.M_theta();
  if (nd > 0) F.block(nz, n + nt, nz, nd) = Hl * param.G_d();
  f.segment(nz, nz) = hl;
  if (nd > 0) {
    F.block(2 * nz, n + nt, nd, nd).setIdentity();
    F.block(2 * nz + nd, n + nt, nd, nd) = -Matrix::Identity(nd, nd);
    f.segment(2 * nz, nd) = dist.d_max;
    f.segment(2 * nz + nd, nd) = dist.d_max;
  }
  out.W = sets::Polyhedron(F, f);
  return out;
}

InvariantSetForTracking invariant_set_for_tracking(
    const model::LinearModel& model, const SteadyStateParametrisation& param, const Constraints& z,
    const Matrix& K, double lambda, const estimation::DisturbanceModel& dist, int max_iterations) {
  InvariantSetForTracking out = invariant_set_data(model, param, z, K, lambda, dist);
  const Index n = out.n, nt = out.n_theta, nd = out.n_d;
  const ProgressStage stage("Gamma, the invariant set for tracking (" +
                            std::to_string(out.W.dim()) + " dimensions)");
  sets::InvariantSetResult res = sets::maximal_invariant_set(out.A_w, out.W, max_iterations);
  out.gamma = std::move(res.set);
  out.iterations = res.iterations;
  out.F_x = out.gamma.H().leftCols(n);
  out.F_theta = out.gamma.H().middleCols(n, nt);
  out.F_d = out.gamma.H().rightCols(nd);
  out.g = out.gamma.h();
  return out;
}

std::shared_ptr<const InvariantSetForTracking> reuse_or_build_invariant_set(
    const std::shared_ptr<const InvariantSetForTracking>& given, const model::LinearModel& model,
    const SteadyStateParametrisation& param, const Constraints& z, const Matrix& K, double lambda,
    const estimation::DisturbanceModel& dist, int max_iterations, const char* name) {
  if (!given) {
    return std::make_shared<const InvariantSetForTracking>(
        invariant_set_for_tracking(model, param, z, K, lambda, dist, max_iterations));
  }
  // Γ is fixed by (A_w, W_λ): the cheap data are rebuilt and compared with the given set's.
  const InvariantSetForTracking mine = invariant_set_data(model, param, z, K, lambda, dist);
  const auto same = [](const Matrix& a, const Matrix& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() && (a - b).cwiseAbs().maxCoeff() <= 0.0;
  };
  const bool match = mine.n == given->n && mine.n_theta == given->n_theta &&
                     mine.n_d == given->n_d && mine.lambda == given->lambda &&
                     same(mine.K, given->K) && same(mine.A_w, given->A_w) &&
                     same(mine.W.H(), given->W.H()) && same(mine.W.h(), given->W.h());
  if (!match) {
    throw InvalidArgument(name,
                          "the given invariant set for tracking was built for another model, "
                          "constraint set, terminal gain K, λ or disturbance model than this "
                          "controller's (A_w or W_λ differ): expected one built for the same");
  }
  return given;
}

sets::Polyhedron standard_terminal_set(const model::LinearModel& model, const Constraints& z,
                                       const Matrix& K, const Vector& x_r, const Vector& u_r,
                                       int max_iterations) {
  const Index n = model.n(), m = model.m();
  z.validate(n, m);
  check_shape(K, m, n, "K");
  check_size(x_r, n, "x_r");
  check_size(u_r, m, "u_r");
  Matrix Hz;
  Vector hz;
  z.stacked(Hz, hz);
  // (e + x_r, K e + u_r) ∈ Z  ⇔  (H_x + H_u K) e <= h − H_x x_r − H_u u_r.
  const Matrix Hx = Hz.leftCols(n), Hu = Hz.rightCols(m);
  const Matrix F = Hx + Hu * K;
  const Vector f = hz - Hx * x_r - Hu * u_r;
  const Matrix A_cl = model.A() + model.B() * K;
  const ProgressStage stage("O_inf, the terminal set");
  sets::InvariantSetResult res =
      sets::maximal_invariant_set(A_cl, sets::Polyhedron(F, f), max_iterations);
  return res.set.translate(x_r);
}

}  // namespace trackmpc::mpc
