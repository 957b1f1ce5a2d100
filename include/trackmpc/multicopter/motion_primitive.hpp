#pragma once
// Minimum-jerk motion primitives of Mueller, Hehn & D'Andrea, "A computationally efficient
// motion primitive for quadrocopter trajectory generation", IEEE T-RO 31(6), 2015
// (theory.md F.1). Each axis is planned independently: the optimal jerk is a quadratic
// j(t) = α t²/2 + β t + γ, found in closed form for every combination of fixed/free final
// position, velocity and acceleration.
#include <array>
#include <cstdint>
#include <limits>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"

namespace trackmpc::multicopter {

/// Bits of a per-axis end-state mask: which final quantities are fixed on that axis. A free
/// quantity's costate vanishes at T (transversality), which gives the closed forms of F.1.
namespace fix {
constexpr std::uint8_t none = 0;
constexpr std::uint8_t position = 1;
constexpr std::uint8_t velocity = 2;
constexpr std::uint8_t acceleration = 4;
constexpr std::uint8_t all = position | velocity | acceleration;
}  // namespace fix

/// A (possibly partial) final state. Only the fixed components are read; free ones may hold
/// anything (even NaN).
struct EndState {
  Vector3 position = Vector3::Zero();      ///< m
  Vector3 velocity = Vector3::Zero();      ///< m/s
  Vector3 acceleration = Vector3::Zero();  ///< m/s²
  /// Per-axis mask of fix:: bits (0..7). Default: everything fixed.
  std::array<std::uint8_t, 3> fixed = {fix::all, fix::all, fix::all};

  /// Position, velocity and acceleration fixed on every axis (mode A of the benchmark).
  static EndState full(const Vector3& p, const Vector3& v, const Vector3& a) noexcept;
  /// Position and velocity fixed, acceleration free (mode B).
  static EndState position_velocity(const Vector3& p, const Vector3& v) noexcept;
  /// Only the position fixed (mode C).
  static EndState position_only(const Vector3& p) noexcept;
  /// Emergency stop: final velocity zero; final acceleration zero too if `zero_acceleration`,
  /// position free (F.0: "an emergency stop, which fixes only the final velocity to zero").
  static EndState stop(bool zero_acceleration = true) noexcept;
  /// The same mask on all three axes.
  static EndState with_mask(const Vector3& p, const Vector3& v, const Vector3& a,
                            std::uint8_t mask) noexcept;
};

/// One minimum-jerk primitive from (p0, v0, a0) over [0, T]. Per axis k
///   s_k(t) = α_k t⁵/120 + β_k t⁴/24 + γ_k t³/6 + a0_k t²/2 + v0_k t + p0_k.
/// Generation and evaluation are real-time safe: noexcept, no allocation.
class MotionPrimitive {
 public:
  MotionPrimitive() = default;

  /// Computes the primitive. Returns Status::InvalidInput (and leaves the primitive invalid,
  /// valid() == false) if T is not a finite positive number, a mask exceeds 7, or any
  /// initial-state component or fixed final component is NaN/Inf. Otherwise Status::Ok.
  Status generate(const Vector3& p0, const Vector3& v0, const Vector3& a0, const EndState& end,
                  double T) noexcept;

  /// The rest of this primitive from time t0 on, re-timed to start at 0: out(t) = this(t0 + t)
  /// for t in [0, T − t0]. The jerk stays quadratic (α' = α, β' = β + αt0, γ' = γ + βt0 +
  /// αt0²/2), so the tail is again a primitive; being a sub-interval, it passes every test the
  /// whole one passed. Returns InvalidInput (out invalid) unless valid() and 0 <= t0 < T.
  /// Real-time safe.
  Status tail(double t0, MotionPrimitive& out) const noexcept;

  /// False until a successful generate() (or tail()), and after a failed one; then every
  /// evaluation (position() ... snap()), the coefficients, the initial state and cost() are NaN
  /// and duration() is 0 (issue 16: a default-constructed primitive used to evaluate to zeros).
  bool valid() const noexcept { return valid_; }
  double duration() const noexcept { return T_; }  ///< T, s (0 when not valid())
  const Vector3& initial_position() const noexcept { return p0_; }
  const Vector3& initial_velocity() const noexcept { return v0_; }
  const Vector3& initial_acceleration() const noexcept { return a0_; }
  /// Coefficients of the jerk j_k(t) = α_k t²/2 + β_k t + γ_k (theory F.1).
  const Vector3& alpha() const noexcept { return alpha_; }
  const Vector3& beta() const noexcept { return beta_; }
  const Vector3& gamma() const noexcept { return gamma_; }

  /// J = (1/T)∫₀ᵀ‖j‖²dt = Σ_k (γ² + βγT + β²T²/3 + αγT²/3 + αβT³/4 + α²T⁴/20) (F.1; the
  /// reference implementation computes the same since October 2015, commit 89e4d3f included:
  /// the extra /20 was only in its first version). Units m²/s⁶.
  double cost() const noexcept { return cost_[0] + cost_[1] + cost_[2]; }
  /// J_k of one axis (k = 0, 1, 2).
  double axis_cost(int k) const noexcept { return cost_[k]; }

  /// States at time t (any t, also outside [0, T]: the polynomial is extrapolated).
  Vector3 position(double t) const noexcept {
    const double t2 = t * t, t3 = t2 * t;
    return p0_ + v0_ * t + a0_ * (t2 / 2) + gamma_ * (t3 / 6) + beta_ * (t3 * t / 24) +
           alpha_ * (t3 * t2 / 120);
  }
  Vector3 velocity(double t) const noexcept {
    const double t2 = t * t;
    return v0_ + a0_ * t + gamma_ * (t2 / 2) + beta_ * (t2 * t / 6) + alpha_ * (t2 * t2 / 24);
  }
  Vector3 acceleration(double t) const noexcept {
    const double t2 = t * t;
    return a0_ + gamma_ * t + beta_ * (t2 / 2) + alpha_ * (t2 * t / 6);
  }
  Vector3 jerk(double t) const noexcept { return gamma_ + beta_ * t + alpha_ * (t * t / 2); }
  /// The snap (time derivative of jerk).
  Vector3 snap(double t) const noexcept { return beta_ + alpha_ * t; }

  /// Ascending monomial coefficients c[0..5] of s_k(t) (for root finding and export).
  std::array<double, 6> position_coefficients(int k) const noexcept {
    return {p0_[k], v0_[k], a0_[k] / 2, gamma_[k] / 6, beta_[k] / 24, alpha_[k] / 120};
  }

 private:
  // NaN until generated (and after a failed generate/tail): an unsolved primitive evaluates to
  // NaN, never to a silent zero trajectory.
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  void invalidate() noexcept;
  template <std::uint8_t M>
  Status generate_uniform(const Vector3& p0, const Vector3& v0, const Vector3& a0,
                          const EndState& end, double T) noexcept;
  void store(const Vector3& p0, const Vector3& v0, const Vector3& a0, double T, const double* a,
             const double* b, const double* c, const double* cost) noexcept;

  Vector3 p0_ = Vector3::Constant(kNaN), v0_ = Vector3::Constant(kNaN),
          a0_ = Vector3::Constant(kNaN);
  Vector3 alpha_ = Vector3::Constant(kNaN), beta_ = Vector3::Constant(kNaN),
          gamma_ = Vector3::Constant(kNaN);
  std::array<double, 3> cost_ = {kNaN, kNaN, kNaN};
  double T_ = 0.0;
  bool valid_ = false;
};

}  // namespace trackmpc::multicopter
