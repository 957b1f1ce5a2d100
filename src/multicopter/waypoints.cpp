#include "trackmpc/multicopter/waypoints.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::multicopter {
namespace {

// Free-derivative flags as a bit mask (bit d−1: derivative d free): no allocation.
std::uint32_t check_free_flags(const std::vector<bool>& flags, int s, const std::string& name) {
  if (flags.empty()) return 0;
  if (static_cast<int>(flags.size()) != s - 1) {
    throw DimensionError(name, "expected " + std::to_string(s - 1) +
                                   " flags (derivatives 1..s-1) or none, got " +
                                   std::to_string(flags.size()));
  }
  std::uint32_t mask = 0;
  for (std::size_t d = 0; d < flags.size(); ++d) {
    if (flags[d]) mask |= std::uint32_t{1} << d;
  }
  return mask;
}

// k!/(k−d)! for 0 ≤ k, d ≤ 2·kMaxOrder, built at compile time by the same products as
// falling_factorial() (so the same numbers as computing them per solver).
constexpr int kMaxOrder = 12;
constexpr int kMaxCoefficients = 2 * kMaxOrder + 1;
struct FallingFactorials {
  double v[kMaxCoefficients][kMaxCoefficients] = {};
  constexpr FallingFactorials() {
    for (int k = 0; k < kMaxCoefficients; ++k)
      for (int d = 0; d < kMaxCoefficients; ++d) v[k][d] = falling_factorial(k, d);
  }
  constexpr double operator()(int k, int d) const noexcept { return v[k][d]; }
};
constexpr FallingFactorials ff_;

// Zero end derivatives for solve() without end states (Dim ≤ 3, s − 1 ≤ 11 columns).
const double kZeros[3 * kMaxOrder] = {};

}  // namespace

template <int Dim>
WaypointSolverT<Dim>::WaypointSolverT(int order, int num_segments, std::vector<bool> head_free,
                                      std::vector<bool> tail_free) {
  if (order < 1) {
    throw InvalidArgument("order", "expected s >= 1 (3 = minimum jerk, 4 = minimum snap), got " +
                                       std::to_string(order));
  }
  if (order > 12) {
    throw InvalidArgument("order",
                          "expected s <= 12 (monomial bases of degree > 23 are too "
                          "ill-conditioned), got " +
                              std::to_string(order));
  }
  if (num_segments < 1) {
    throw InvalidArgument("num_segments", "expected at least 1 segment (2 waypoints), got " +
                                              std::to_string(num_segments));
  }
  s_ = order;
  m_ = num_segments;
  head_free_ = check_free_flags(head_free, s_, "head_free");
  tail_free_ = check_free_flags(tail_free, s_, "tail_free");
  const int n = 2 * s_;
  // The fixed per-solver set-up is small and allocation-light (issue 18: construct + solve at
  // K = 10 was 1.1-1.2x MINCO's): the factorial table is a compile-time constant, the energy
  // weights and the powers are fixed-size members, the flags bit masks, the rest state a
  // static zero; what remains allocated is the band, the trajectory and the adjoint.
  for (int i = s_; i < n; ++i)
    for (int j = s_; j < n; ++j) weight(i, j) = ff_(i, s_) * ff_(j, s_) / (i + j - 2 * s_ + 1);
  lu_.resize(n * m_, n, n, head_free_ != 0 || tail_free_ != 0);
  traj_.degree_ = n - 1;
  traj_.durations_.setOnes(m_);
  traj_.starts_.resize(m_ + 1);
  traj_.recompute_starts();
  traj_.coefficients_.setConstant(static_cast<Index>(n) * m_, Dim,
                                  std::numeric_limits<double>::quiet_NaN());  // not solved yet
  adjoint_.resize(static_cast<Index>(n) * m_, Dim);
}

template <int Dim>
int WaypointSolverT<Dim>::head_row_derivative(int d) const noexcept {
  // Fixed derivative d: p^(d)(0) = given; free: the natural condition p^(2s−1−d)(0) = 0.
  return (d > 0 && ((head_free_ >> (d - 1)) & 1u)) ? 2 * s_ - 1 - d : d;
}

template <int Dim>
int WaypointSolverT<Dim>::tail_row_derivative(int d) const noexcept {
  return (d > 0 && ((tail_free_ >> (d - 1)) & 1u)) ? 2 * s_ - 1 - d : d;
}

template <int Dim>
void WaypointSolverT<Dim>::add_row(int row, int seg, double /*T*/, int derivative,
                                   double sign) noexcept {
  // Row of "derivative of segment seg at its end time T": Σ_k k!/(k−d)! T^(k−d) c_k, with
  // powers_ holding T^0.. for the current T.
  const int n = 2 * s_;
  const int col0 = seg * n;
  for (int k = derivative; k < n; ++k) {
    lu_(row, col0 + k) += sign * ff_(k, derivative) * powers_[k - derivative];
  }
}

template <int Dim>
Status WaypointSolverT<Dim>::solve(const Eigen::Ref<const Points>& waypoints,
                                   VectorCRef durations) noexcept {
  // Rest at both ends: zero end derivatives.
  const Eigen::Map<const EndDerivatives> rest(kZeros, Dim, s_ - 1);
  return solve(waypoints, durations, rest, rest);
}

template <int Dim>
Status WaypointSolverT<Dim>::solve(const Eigen::Ref<const Points>& waypoints, VectorCRef durations,
                                   const Eigen::Ref<const EndDerivatives>& head,
                                   const Eigen::Ref<const EndDerivatives>& tail) noexcept {
  const Status status = solve_system(waypoints, durations, head, tail);
  // A failed solve leaves no half-valid trajectory behind: NaN coefficients, solved() false.
  if (status != Status::Ok) {
    solved_ = false;
    traj_.coefficients_.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  return status;
}

template <int Dim>
Status WaypointSolverT<Dim>::solve_system(const Eigen::Ref<const Points>& waypoints,
                                          VectorCRef durations,
                                          const Eigen::Ref<const EndDerivatives>& head,
                                          const Eigen::Ref<const EndDerivatives>& tail) noexcept {
  solved_ = false;
  const int s = s_, m = m_, n = 2 * s_;
  if (waypoints.cols() != m + 1 || durations.size() != m || head.cols() != s - 1 ||
      tail.cols() != s - 1) {
    return Status::InvalidInput;
  }
  if (!waypoints.allFinite() || !head.allFinite() || !tail.allFinite()) return Status::InvalidInput;
  for (Index i = 0; i < m; ++i) {
    if (!std::isfinite(durations(i)) || !(durations(i) > 0.0)) return Status::InvalidInput;
  }
  traj_.durations_ = durations;
  traj_.recompute_starts();
  auto& b = traj_.coefficients_;
  b.setZero();
  lu_.set_zero();

  auto load_powers = [&](double T) {
    double p = 1.0;
    for (int k = 0; k <= n; ++k) {
      powers_[k] = p;
      p *= T;
    }
  };

  // Head rows: derivatives 0..s−1 of segment 0 at τ = 0.
  for (int d = 0; d < s; ++d) {
    const int e = head_row_derivative(d);
    lu_(d, e) = ff_(e, e);
    if (e == d) {
      if (d == 0) {
        b.row(0) = waypoints.col(0).transpose();
      } else {
        b.row(d) = head.col(d - 1).transpose();
      }
    }
  }
  // Interior waypoint j (between segments j−1 and j), MINCO's row order (theory.md F.4):
  // continuity of derivatives s..2s−2, position = q_j, continuity of derivatives 0..s−1.
  for (int j = 1; j < m; ++j) {
    const int base = s + (j - 1) * n;
    load_powers(durations(j - 1));
    for (int r = 0; r < s - 1; ++r) {
      const int d = s + r;
      add_row(base + r, j - 1, 0.0, d, 1.0);
      lu_(base + r, j * n + d) = -ff_(d, d);
    }
    add_row(base + s - 1, j - 1, 0.0, 0, 1.0);
    b.row(base + s - 1) = waypoints.col(j).transpose();
    for (int r = s; r < n; ++r) {
      const int d = r - s;
      add_row(base + r, j - 1, 0.0, d, 1.0);
      lu_(base + r, j * n + d) = -ff_(d, d);
    }
  }
  // Tail rows: derivatives 0..s−1 of the last segment at its end.
  {
    const int base = n * m - s;
    load_powers(durations(m - 1));
    for (int d = 0; d < s; ++d) {
      const int e = tail_row_derivative(d);
      add_row(base + d, m - 1, 0.0, e, 1.0);
      if (e == d) {
        if (d == 0) {
          b.row(base) = waypoints.col(m).transpose();
        } else {
          b.row(base + d) = tail.col(d - 1).transpose();
        }
      }
    }
  }
  if (!lu_.factorize()) return Status::NumericalFailure;
  lu_.solve(b);
  if (!b.allFinite()) return Status::NumericalFailure;
  // Finite coefficients can still overflow every later use (issue 16: a waypoint at 1e300 gave
  // a finite trajectory whose ‖a + g‖² and energy are inf, so thrust and rates were inf/NaN):
  // the solution is accepted only if its energy ∫‖p⁽ˢ⁾‖² is finite (O(M s²), no allocation).
  solved_ = true;
  if (!std::isfinite(energy())) {
    solved_ = false;
    return Status::NumericalFailure;
  }
  return Status::Ok;
}

template <int Dim>
double WaypointSolverT<Dim>::energy() const noexcept {
  if (!solved_) return std::numeric_limits<double>::quiet_NaN();
  const int s = s_, n = 2 * s_;
  const auto& c = traj_.coefficients_;
  double total = 0.0;
  for (int seg = 0; seg < m_; ++seg) {
    const double T = traj_.durations_(seg);
    const int base = seg * n;
    // T^(i+j−2s+1) for i, j ≥ s: exponents 1..2s−1.
    double pw[64];
    pw[0] = 1.0;
    for (int e = 1; e < n && e < 64; ++e) pw[e] = pw[e - 1] * T;
    for (int i = s; i < n; ++i) {
      total += weight(i, i) * pw[2 * (i - s) + 1] * c.row(base + i).squaredNorm();
      for (int j = i + 1; j < n; ++j) {
        total += 2.0 * weight(i, j) * pw[i + j - 2 * s + 1] * c.row(base + i).dot(c.row(base + j));
      }
    }
  }
  return total;
}

template <int Dim>
Status WaypointSolverT<Dim>::gradient(VectorRef grad_durations,
                                      Eigen::Ref<Points> grad_waypoints) noexcept {
  if (!solved_) return Status::NotSetUp;
  const int s = s_, m = m_, n = 2 * s_;
  if (grad_durations.size() != m || grad_waypoints.cols() != m + 1) return Status::InvalidInput;
  const auto& c = traj_.coefficients_;
  // ∂J/∂c = 2 Q c, block by block (rows of coefficients below s have no weight).
  for (int seg = 0; seg < m; ++seg) {
    const double T = traj_.durations_(seg);
    const int base = seg * n;
    double pw[64];
    pw[0] = 1.0;
    for (int e = 1; e < n && e < 64; ++e) pw[e] = pw[e - 1] * T;
    for (int i = 0; i < s; ++i) adjoint_.row(base + i).setZero();
    for (int i = s; i < n; ++i) {
      adjoint_.row(base + i).setZero();
      for (int j = s; j < n; ++j) {
        adjoint_.row(base + i) += (2.0 * weight(i, j) * pw[i + j - 2 * s + 1]) * c.row(base + j);
      }
    }
  }
  lu_.solve_transposed(adjoint_);  // G = M⁻ᵀ ∂J/∂c
  // ∂J/∂T_i: explicit ‖p_i⁽ˢ⁾(T_i)‖², minus Gᵀ(∂M/∂T_i)c where the rows of segment i at its end
  // time T_i ("derivative e of segment i at T_i") differentiate to p_i^(e+1)(T_i).
  for (int i = 0; i < m; ++i) {
    const double T = traj_.durations_(i);
    double g = traj_.evaluate_segment(i, T, s).squaredNorm();
    if (i < m - 1) {
      const int base = s + i * n;
      for (int r = 0; r < n; ++r) {
        const int e = r < s - 1 ? s + r : (r == s - 1 ? 0 : r - s);
        g -= adjoint_.row(base + r).dot(traj_.evaluate_segment(i, T, e + 1).transpose());
      }
    } else {
      const int base = n * m - s;
      for (int d = 0; d < s; ++d) {
        const int e = tail_row_derivative(d);
        g -= adjoint_.row(base + d).dot(traj_.evaluate_segment(i, T, e + 1).transpose());
      }
    }
    grad_durations(i) = g;
  }
  grad_waypoints.col(0) = adjoint_.row(0).transpose();
  for (int j = 1; j < m; ++j)
    grad_waypoints.col(j) = adjoint_.row(s + (j - 1) * n + s - 1).transpose();
  grad_waypoints.col(m) = adjoint_.row(n * m - s).transpose();
  return Status::Ok;
}

template class WaypointSolverT<1>;
template class WaypointSolverT<3>;

namespace {

void check_waypoint_problem(Index rows, Index duration_count, int order) {
  if (order < 1) {
    throw InvalidArgument("order", "expected s >= 1 (3 = minimum jerk, 4 = minimum snap), got " +
                                       std::to_string(order));
  }
  if (rows < 2) {
    throw InvalidArgument("waypoints",
                          "expected at least 2 waypoints, got " + std::to_string(rows));
  }
  if (duration_count != rows - 1) {
    throw DimensionError("durations", "expected " + std::to_string(rows - 1) +
                                          " durations (one per segment between " +
                                          std::to_string(rows) + " waypoints), got " +
                                          std::to_string(duration_count));
  }
}

void check_durations_positive(VectorCRef durations) {
  for (Index i = 0; i < durations.size(); ++i) {
    if (!std::isfinite(durations(i)) || !(durations(i) > 0.0)) {
      throw InvalidArgument("durations", "expected finite durations > 0 s, got " +
                                             std::to_string(durations(i)) + " at index " +
                                             std::to_string(i));
    }
  }
}

}  // namespace

PiecewisePolynomial minimum_derivative_trajectory(MatrixCRef waypoints, VectorCRef durations,
                                                  int order, MatrixCRef head, MatrixCRef tail,
                                                  std::vector<bool> head_free,
                                                  std::vector<bool> tail_free) {
  check_waypoint_problem(waypoints.rows(), durations.size(), order);
  if (waypoints.cols() != 3) {
    throw DimensionError("waypoints", "expected a Kx3 matrix (one waypoint per row), got " +
                                          shape_string(waypoints.rows(), waypoints.cols()));
  }
  check_finite(waypoints, "waypoints");
  check_durations_positive(durations);
  check_shape(head, 3, order - 1, "head");
  check_shape(tail, 3, order - 1, "tail");
  check_finite(head, "head");
  check_finite(tail, "tail");
  WaypointSolver solver(order, static_cast<int>(durations.size()), std::move(head_free),
                        std::move(tail_free));
  const WaypointSolver::Points q = waypoints.transpose();
  const Status status = solver.solve(q, durations, head, tail);
  if (status != Status::Ok) {
    throw NumericalError(
        std::string("minimum_derivative_trajectory: the banded solve failed or overflowed (") +
        to_string(status) + ")");
  }
  return solver.trajectory();
}

PiecewisePolynomial minimum_derivative_trajectory(MatrixCRef waypoints, VectorCRef durations,
                                                  int order) {
  const Index cols = order >= 1 ? order - 1 : 0;
  const Matrix zero = Matrix::Zero(3, cols);
  return minimum_derivative_trajectory(waypoints, durations, order, zero, zero, {}, {});
}

PiecewisePolynomial1 minimum_derivative_trajectory_1d(VectorCRef waypoints, VectorCRef durations,
                                                      int order) {
  check_waypoint_problem(waypoints.size(), durations.size(), order);
  check_finite(waypoints, "waypoints");
  check_durations_positive(durations);
  WaypointSolver1 solver(order, static_cast<int>(durations.size()));
  const WaypointSolver1::Points q = waypoints.transpose();
  const Status status = solver.solve(q, durations);
  if (status != Status::Ok) {
    throw NumericalError(
        std::string("minimum_derivative_trajectory_1d: the banded solve failed (") +
        to_string(status) + ")");
  }
  return solver.trajectory();
}

}  // namespace trackmpc::multicopter
