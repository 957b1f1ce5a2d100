#pragma once
// Piecewise polynomials in monomial form, one polynomial per segment in local time.
//
// Segment i runs over global time [t_i, t_i + T_i] (t_0 = 0) and holds, per axis, the
// coefficients c_{i,0..n} of p_i(τ) = Σ_k c_{i,k} τ^k with τ = t − t_i ∈ [0, T_i]. This is the
// representation of the minimum-derivative trajectories of theory.md F.2–F.4 (the MINCO
// coefficient vector c is exactly the coefficient matrix stored here).
#include <Eigen/Core>

#include "trackmpc/core/types.hpp"

namespace trackmpc::multicopter {

/// k!/(k−d)! (the factor of τ^(k−d) in the d-th derivative of τ^k); 0 when d > k.
constexpr double falling_factorial(int k, int d) noexcept {
  if (d > k) return 0.0;
  double f = 1.0;
  for (int j = 0; j < d; ++j) f *= static_cast<double>(k - j);
  return f;
}

template <int Dim>
class WaypointSolverT;

/// A Dim-dimensional piecewise polynomial of any degree (Dim = 3: positions, Dim = 1: yaw).
///
/// Construction and set_durations() allocate and validate (they throw trackmpc errors);
/// every evaluation and query is real-time safe (noexcept, no allocation).
template <int Dim>
class PiecewisePolynomialT {
 public:
  using Point = Eigen::Matrix<double, Dim, 1>;
  /// Row i·(degree+1) + k holds the coefficients of τ^k of segment i, one column per axis
  /// (row-major for Dim > 1, so that one coefficient row is contiguous).
  using Coefficients =
      Eigen::Matrix<double, Eigen::Dynamic, Dim, (Dim == 1 ? Eigen::ColMajor : Eigen::RowMajor)>;

  /// An empty polynomial (no segments). Evaluating it returns zero.
  PiecewisePolynomialT() = default;
  /// Zero coefficients of the given degree over the given durations (all > 0). Allocates.
  PiecewisePolynomialT(int degree, VectorCRef durations);
  /// From durations (M entries > 0) and an (M·(degree+1)) x Dim coefficient matrix; the degree
  /// is inferred from the row count. Throws InvalidArgument / DimensionError on bad input.
  PiecewisePolynomialT(VectorCRef durations, const Eigen::Ref<const Coefficients>& coefficients);

  int degree() const noexcept { return degree_; }
  int num_segments() const noexcept { return static_cast<int>(durations_.size()); }
  bool empty() const noexcept { return durations_.size() == 0; }
  /// Σ T_i, seconds.
  double total_duration() const noexcept { return empty() ? 0.0 : starts_(starts_.size() - 1); }
  /// T_i, seconds (i in [0, num_segments)).
  double duration(int i) const noexcept { return durations_(i); }
  /// t_i = Σ_{j<i} T_j; start_time(num_segments()) = total_duration().
  double start_time(int i) const noexcept { return starts_(i); }
  const Vector& durations() const noexcept { return durations_; }
  const Coefficients& coefficients() const noexcept { return coefficients_; }
  /// The (degree+1) x Dim coefficients of segment i.
  auto segment_coefficients(int i) const noexcept {
    return coefficients_.middleRows(static_cast<Index>(i) * (degree_ + 1), degree_ + 1);
  }

  /// The segment containing t (binary search). t is clamped to [0, total_duration()]; a knot
  /// time belongs to the segment that starts there (the last knot to the last segment).
  int segment_index(double t) const noexcept;
  /// The derivative-th derivative at global time t. Real-time safe. Outside [0, total] the
  /// time is clamped (no extrapolation); derivatives above the degree are zero.
  Point evaluate(double t, int derivative = 0) const noexcept;
  /// The derivative-th derivative of segment i at local time tau (not clamped).
  Point evaluate_segment(int i, double tau, int derivative = 0) const noexcept;

  /// ∫_0^T ‖p^(s)(t)‖² dt in closed form (Σ_i cᵢᵀ Q_i cᵢ with Richter's Q, theory.md F.3).
  double energy(int s) const noexcept;

  /// Replaces the durations (same count, all > 0) keeping the coefficients. Throws.
  void set_durations(VectorCRef durations);
  /// Time scaling T → kT (theory.md F.2): every duration is multiplied by k > 0 and the d-th
  /// derivative at the corresponding time is divided by k^d (c_{i,j} → c_{i,j} / k^j).
  /// Throws InvalidArgument unless k > 0 and finite.
  void scale_time(double k);

 private:
  friend class WaypointSolverT<Dim>;
  void recompute_starts() noexcept;

  int degree_ = 0;
  Vector durations_;
  Vector starts_ = Vector::Zero(1);
  Coefficients coefficients_;
};

using PiecewisePolynomial = PiecewisePolynomialT<3>;
using PiecewisePolynomial1 = PiecewisePolynomialT<1>;

extern template class PiecewisePolynomialT<1>;
extern template class PiecewisePolynomialT<3>;

}  // namespace trackmpc::multicopter
