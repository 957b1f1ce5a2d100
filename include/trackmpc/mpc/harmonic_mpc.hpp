#pragma once
// Harmonic MPC for tracking (HMPC): Krupa, Limon & Alamo, harmonic MPC for set-point tracking,
// arXiv 2004.07810, and its extension to periodic references, Krupa, Limon, Bemporad & Alamo,
// "Harmonic model predictive control for tracking periodic references", arXiv 2310.16723. The
// artificial reference of the MPC for tracking is a single harmonic of frequency ω = 2π/T,
//
//   x_h(j) = x_e + x_sin sin(ωj) + x_cos cos(ωj),   u_h(j) = u_e + u_sin sin(ωj) + u_cos cos(ωj),
//
// a trajectory of the model (x_h(j+1) = A x_h(j) + B u_h(j) (+ B_d d̂) for all j), which holds
// iff (H1)
//   x_e = A x_e + B u_e (+ B_d d̂),
//   x_sin cos ω − x_cos sin ω = A x_sin + B u_sin,   x_sin sin ω + x_cos cos ω = A x_cos + B u_cos.
//
// The harmonic stays in λZ at every phase iff, for every row a_lᵀ(x; u) <= b_l of λZ,
//   a_lᵀ e + ‖(a_lᵀ s, a_lᵀ c)‖₂ <= b_l     (e, s, c = the (x; u) parts of _e, _sin, _cos),
// a second-order cone (the paper's admissible harmonic signals). Here each cone is replaced by
// its polyhedral inner approximation with M facets (H2)
//   cos(π/M)·a_lᵀe + cos(θ_k)·a_lᵀs + sin(θ_k)·a_lᵀc <= cos(π/M)·b_l,   θ_k = 2πk/M, k < M:
// the regular M-gon inscribed in the circle of radius b_l − a_lᵀe (its vertices lie on it), so
// (H2) implies the cone. M must be a multiple of T: the shift by one sample rotates (s, c) by ω,
// which maps this M-gon onto itself, so the shifted harmonic stays feasible (recursive
// feasibility with the polygon as with the exact cone).
//
//   min  Σ_{j<N} ‖x(j) − x_h(j)‖²_Q + ‖u(j) − u_h(j)‖²_R + V_h
//   V_h = Σ_{j=0}^{T−1} ‖C x_h(j) + D u_h(j) (+ D_d d̂) − r(k+j)‖²_S    (the same window cost as
//         the periodic MPC; for a harmonic reference it is T‖y_e − r_e‖² + T/2‖y_sin − r_sin‖²
//         + T/2‖y_cos − r_cos‖², a weighting of the paper's offset cost)
//   s.t. x(0) = x, x(j+1) = A x(j) + B u(j) (+ B_d d̂), (x(j), u(j)) ∈ Z (j < N), x(N) = x_h(N),
//        (H1), (H2).
//
// QP: N·m + 3(n+m) variables, independent of T (the window only changes the size of the
// per-sample data) and 4n equalities ((H1) and the terminal equality), which are substituted out
// (settings.eliminate_equalities, as in the periodic MPC: u(N−1), ... and u_e, u_sin, u_cos
// become affine functions of the other variables and of p), leaving N·m + 3(n+m) − 4n
// variables, no equality and (N−1)n + N·q + M·(2(n+m) + q) inequality rows plus one per
// eliminated input of the horizon (its bounds).
#include <memory>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/model/linear_model.hpp"
#include "trackmpc/mpc/constraints.hpp"
#include "trackmpc/mpc/controller.hpp"
#include "trackmpc/qp/problem.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc {

struct HarmonicMpcSettings {
  Index horizon = 5;     ///< N >= 1
  Index period = 0;      ///< T >= 3 (samples): ω = 2π/T and the window r(k..k+T−1) (required)
  Matrix Q;              ///< n x n SPD; empty = identity
  Matrix R;              ///< m x m SPD; empty = identity
  Matrix S;              ///< p x p SPD weight of V_h; empty = 100·I
  Matrix K;              ///< gain of the TerminalLaw fallback; empty = LQR(Q, R)
  double lambda = 0.99;  ///< the harmonic lies in λZ, λ ∈ (0, 1)
  /// M, the facets of each cone's inner polygon (H2): a multiple of T, >= 3; 0 = the smallest
  /// multiple of T that is >= 16 (T = 20: M = 20, the polygon's inradius is cos(π/20) = 0.988
  /// of the circle's radius).
  Index facets = 0;
  bool shift_warm_start = true;  ///< the previous working set shifted by one sample (as periodic)
  /// Substitute the 4n equalities out of the QP (the same minimiser, 4n fewer variables); false:
  /// keep them as equality rows (the formulation before, for comparison).
  bool eliminate_equalities = true;
  /// With the exact equality penalty in H (as the periodic MPC), if the QP is still not strictly
  /// convex, reg·‖V_0ᵀz‖² on the null space V_0 of H only, reg = max(this, 1e-7·λ_max(H)): the
  /// polygon rows make the dual active set fail on an H conditioned worse than about 1e7.
  double regularisation = 1e-10;
  qp::QpSettings qp;
  double tol_state = 1e-9;
};

/// The core's (x_s, u_s, y_s) is the harmonic at the current sample: x_h(0) = x_e + x_cos, ...
struct HarmonicMpcResult : ControlResult {
  Vector x_e, x_sin, x_cos;  ///< x_h(j) = x_e + x_sin sin(ωj) + x_cos cos(ωj)
  Vector u_e, u_sin, u_cos;
  Matrix y_h;                ///< p x T, y_h(j) (pairs r(k+j))
  double offset_cost = 0.0;  ///< V_h at the optimum (cost includes it)
};

class HarmonicMpcForTracking final : public Controller {
 public:
  /// Allocates; throws InvalidArgument/DimensionError naming the argument (settings.period,
  /// settings.facets, settings.horizon, settings.Q/R/S/K, settings.lambda, constraints.*,
  /// disturbance.*).
  HarmonicMpcForTracking(const model::LinearModel& model, const Constraints& constraints,
                         const HarmonicMpcSettings& settings,
                         const estimation::DisturbanceModel& disturbance = {});
  ~HarmonicMpcForTracking() override;
  HarmonicMpcForTracking(HarmonicMpcForTracking&&) noexcept;
  HarmonicMpcForTracking& operator=(HarmonicMpcForTracking&&) noexcept;

  const char* name() const noexcept override { return "harmonic_mpc_for_tracking"; }
  Index nx() const noexcept override;
  Index nu() const noexcept override;
  Index ny() const noexcept override;
  Index nd() const noexcept override;
  Index preview() const noexcept override;  ///< T − 1

  /// Real-time safe, as PeriodicMpcForTracking::control (the fallback rotates the harmonic by
  /// ω per sample).
  const HarmonicMpcResult& control(const VectorCRef& x, const MatrixCRef& r,
                                   const VectorCRef& d_hat) noexcept override;
  const HarmonicMpcResult& control(const VectorCRef& x, const MatrixCRef& r) noexcept {
    return control(x, r, no_disturbance());
  }
  const HarmonicMpcResult& result() const noexcept override;
  void reset() noexcept override;

  // ---- set-up-time analysis (allocating) ----
  /// The feasible (x, z) of the QP, z its variables: a polyhedron that does not depend on the
  /// reference (the reference enters the cost only), at d̂ (empty: 0).
  sets::Polyhedron feasible_set_lifted(const Vector& d_hat = Vector()) const;
  /// The feasible set, i.e. the domain of attraction, projected onto (x_i, x_j).
  sets::Polygon feasible_set(Index i = 0, Index j = 1, const Vector& d_hat = Vector()) const;

  Index horizon() const noexcept;
  Index period() const noexcept;
  Index facets() const noexcept;
  const HarmonicMpcSettings& settings() const noexcept;
  /// N·m + 3(n+m) − 4n and 0 (settings.eliminate_equalities), else N·m + 3(n+m) and 4n.
  Index qp_variables() const noexcept;
  Index qp_equalities() const noexcept;
  Index qp_constraints() const noexcept;
  double regularisation() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackmpc::mpc
