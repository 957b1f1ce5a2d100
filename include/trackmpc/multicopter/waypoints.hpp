#pragma once
// Minimum-derivative trajectories through waypoints: min ∫‖p⁽ˢ⁾‖² dt with given segment
// durations, solved by MINCO's banded linear system (theory.md F.4; Wang et al., IEEE T-RO 38
// (2022)).
//
// Optimality (F.4): every segment is a polynomial of degree 2s−1, the trajectory is C^(2s−2)
// at interior waypoints, and the 2sM coefficients solve M(T) c = b(q), a banded system with
// lower and upper bandwidth 2s, factorised by banded LU in O(M).
//
// Free end derivatives. If derivative m (1 ≤ m ≤ s−1) is left free at an end, the first
// variation of ∫‖p⁽ˢ⁾‖² contains the boundary term Σ_{k=0}^{s−1} (−1)^k p^(s+k)·δp^(s−1−k);
// δp^(m) is arbitrary there, so its multiplier must vanish: the natural boundary condition
// p^(2s−1−m) = 0 replaces p^(m) = given. All of 1..s−1 free gives p^(s..2s−2) = 0 at that end
// (the "natural" spline conditions). Those rows have a zero on the diagonal, so the solver then
// uses banded LU with partial pivoting (upper bandwidth 4s) instead of the pivot-free one.
#include <cstdint>
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/multicopter/detail/banded_lu.hpp"
#include "trackmpc/multicopter/piecewise_polynomial.hpp"

namespace trackmpc::multicopter {

/// A reusable minimum-derivative waypoint solver for a fixed order s and segment count M.
///
/// Lifecycle: construct (validates and allocates everything for M segments) → solve() any
/// number of times with new waypoints and durations (real-time safe: noexcept, no allocation)
/// → read trajectory(), energy(), gradient().
template <int Dim>
class WaypointSolverT {
 public:
  /// Waypoints as columns: Dim x (M+1), first = start position, last = end position.
  using Points = Eigen::Matrix<double, Dim, Eigen::Dynamic>;
  /// End derivatives as columns: Dim x (s−1), column d−1 = derivative d (1 ≤ d ≤ s−1).
  using EndDerivatives = Eigen::Matrix<double, Dim, Eigen::Dynamic>;

  /// order = s ≥ 1 (3: minimum jerk, 4: minimum snap), num_segments = M ≥ 1 (M+1 waypoints).
  /// head_free / tail_free: empty (all end derivatives fixed) or s−1 flags, flag d−1 for
  /// derivative d. Throws InvalidArgument on bad input. Allocates.
  WaypointSolverT(int order, int num_segments, std::vector<bool> head_free = {},
                  std::vector<bool> tail_free = {});

  int order() const noexcept { return s_; }
  int num_segments() const noexcept { return m_; }
  /// Size of the linear system, 2sM.
  int system_size() const noexcept { return 2 * s_ * m_; }

  /// Rest at both ends (all fixed end derivatives zero). Real-time safe. Returns Ok,
  /// InvalidInput (wrong sizes, non-finite data, a duration ≤ 0) or NumericalFailure
  /// (a zero pivot, or a solution that overflows: non-finite coefficients or energy); on
  /// failure trajectory() is not valid.
  Status solve(const Eigen::Ref<const Points>& waypoints, VectorCRef durations) noexcept;
  /// With given end derivatives (Dim x (s−1) each; entries of free derivatives are ignored).
  Status solve(const Eigen::Ref<const Points>& waypoints, VectorCRef durations,
               const Eigen::Ref<const EndDerivatives>& head,
               const Eigen::Ref<const EndDerivatives>& tail) noexcept;

  /// True after a successful solve(); false before the first one and after a failed one.
  bool solved() const noexcept { return solved_; }
  /// The last solution (degree 2s−1, M segments). Unless solved(), its coefficients are NaN, so
  /// it evaluates to NaN (issue 16: before solve() it used to evaluate to zeros).
  const PiecewisePolynomialT<Dim>& trajectory() const noexcept { return traj_; }
  /// ∫‖p⁽ˢ⁾‖² of the last solution in closed form (Σ cᵢᵀQ(Tᵢ)cᵢ); NaN unless solved().
  /// Real-time safe.
  double energy() const noexcept;
  /// Gradients of energy() with respect to the durations (size M) and the waypoints
  /// (Dim x (M+1)) by MINCO's adjoint (theory.md F.4): G = M⁻ᵀ ∂J/∂c,
  /// ∂J/∂q_j = G's position row of waypoint j, ∂J/∂T_i = ‖p_i⁽ˢ⁾(T_i)‖² − Gᵀ(∂M/∂T_i)c.
  /// Real-time safe; requires a successful solve() (else NotSetUp) and correctly sized outputs
  /// (else InvalidInput).
  Status gradient(VectorRef grad_durations, Eigen::Ref<Points> grad_waypoints) noexcept;

 private:
  Status solve_system(const Eigen::Ref<const Points>& waypoints, VectorCRef durations,
                      const Eigen::Ref<const EndDerivatives>& head,
                      const Eigen::Ref<const EndDerivatives>& tail) noexcept;
  void add_row(int row, int seg, double T, int derivative, double sign) noexcept;
  int head_row_derivative(int d) const noexcept;
  int tail_row_derivative(int d) const noexcept;

  int s_ = 0;
  int m_ = 0;
  std::uint32_t head_free_ = 0, tail_free_ = 0;  // bit d−1: derivative d free
  bool solved_ = false;
  // [i!/(i−s)!][j!/(j−s)!]/(i+j−2s+1) for s ≤ i, j < 2s, row-major in s x s (s ≤ 12)
  double weights_[144] = {};
  double powers_[25] = {};  // T^0..T^(2s)
  double& weight(int i, int j) noexcept { return weights_[(i - s_) * s_ + (j - s_)]; }
  double weight(int i, int j) const noexcept { return weights_[(i - s_) * s_ + (j - s_)]; }
  detail::BandedLu lu_;
  PiecewisePolynomialT<Dim> traj_;
  typename PiecewisePolynomialT<Dim>::Coefficients adjoint_;
};

using WaypointSolver = WaypointSolverT<3>;
using WaypointSolver1 = WaypointSolverT<1>;

extern template class WaypointSolverT<1>;
extern template class WaypointSolverT<3>;

/// Set-up convenience: the minimum-derivative trajectory of order s through K ≥ 2 waypoints
/// (K x 3, one waypoint per row) with K−1 durations, at rest at both ends. Throws
/// InvalidArgument naming the argument for fewer than 2 waypoints, non-finite waypoints,
/// durations that are not > 0, a wrong count of durations or s < 1. Allocates.
PiecewisePolynomial minimum_derivative_trajectory(MatrixCRef waypoints, VectorCRef durations,
                                                  int order);
/// The same with end derivatives (3 x (s−1) each, column d−1 = derivative d) and free flags.
PiecewisePolynomial minimum_derivative_trajectory(MatrixCRef waypoints, VectorCRef durations,
                                                  int order, MatrixCRef head, MatrixCRef tail,
                                                  std::vector<bool> head_free,
                                                  std::vector<bool> tail_free);
/// 1-D version (yaw): K waypoints as a vector.
PiecewisePolynomial1 minimum_derivative_trajectory_1d(VectorCRef waypoints, VectorCRef durations,
                                                      int order);

}  // namespace trackmpc::multicopter
