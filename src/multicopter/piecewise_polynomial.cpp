#include "trackmpc/multicopter/piecewise_polynomial.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::multicopter {
namespace {

void check_durations(VectorCRef durations, const std::string& name) {
  if (durations.size() < 1) {
    throw DimensionError(name, "expected at least one segment duration, got none");
  }
  for (Index i = 0; i < durations.size(); ++i) {
    if (!std::isfinite(durations(i)) || !(durations(i) > 0.0)) {
      throw InvalidArgument(name, "expected finite durations > 0 s, got " +
                                      std::to_string(durations(i)) + " at index " +
                                      std::to_string(i));
    }
  }
}

}  // namespace

template <int Dim>
PiecewisePolynomialT<Dim>::PiecewisePolynomialT(int degree, VectorCRef durations) {
  if (degree < 0) {
    throw InvalidArgument("degree", "expected a degree >= 0, got " + std::to_string(degree));
  }
  check_durations(durations, "durations");
  degree_ = degree;
  durations_ = durations;
  starts_.resize(durations.size() + 1);
  coefficients_ = Coefficients::Zero(durations.size() * (degree + 1), Dim);
  recompute_starts();
}

template <int Dim>
PiecewisePolynomialT<Dim>::PiecewisePolynomialT(
    VectorCRef durations, const Eigen::Ref<const Coefficients>& coefficients) {
  check_durations(durations, "durations");
  const Index m = durations.size();
  if (coefficients.rows() == 0 || coefficients.rows() % m != 0) {
    throw DimensionError("coefficients", "expected M*(degree+1) rows for M = " + std::to_string(m) +
                                             " segments, got " +
                                             std::to_string(coefficients.rows()) + " rows");
  }
  check_finite(coefficients, "coefficients");
  degree_ = static_cast<int>(coefficients.rows() / m) - 1;
  durations_ = durations;
  starts_.resize(m + 1);
  coefficients_ = coefficients;
  recompute_starts();
}

template <int Dim>
void PiecewisePolynomialT<Dim>::recompute_starts() noexcept {
  // Sized by the caller's allocation path (constructor / set_durations) or already right.
  double t = 0.0;
  starts_(0) = 0.0;
  for (Index i = 0; i < durations_.size(); ++i) {
    t += durations_(i);
    starts_(i + 1) = t;
  }
}

template <int Dim>
int PiecewisePolynomialT<Dim>::segment_index(double t) const noexcept {
  const int m = num_segments();
  if (m <= 1 || !(t > 0.0)) return 0;
  // First start time strictly greater than t, minus one.
  const double* begin = starts_.data();
  const double* it = std::upper_bound(begin + 1, begin + m, t);
  return static_cast<int>(it - begin) - 1;
}

template <int Dim>
typename PiecewisePolynomialT<Dim>::Point PiecewisePolynomialT<Dim>::evaluate_segment(
    int i, double tau, int derivative) const noexcept {
  Point value = Point::Zero();
  if (derivative > degree_ || derivative < 0 || empty()) return value;
  const Index base = static_cast<Index>(i) * (degree_ + 1);
  // Horner on Σ_{k≥d} c_k k!/(k−d)! τ^{k−d}.
  for (int k = degree_; k >= derivative; --k) {
    value =
        value * tau + falling_factorial(k, derivative) * coefficients_.row(base + k).transpose();
  }
  return value;
}

template <int Dim>
typename PiecewisePolynomialT<Dim>::Point PiecewisePolynomialT<Dim>::evaluate(
    double t, int derivative) const noexcept {
  if (empty()) return Point::Zero();
  const double total = total_duration();
  if (!(t > 0.0)) t = 0.0;  // also maps NaN to 0
  if (t > total) t = total;
  const int i = segment_index(t);
  return evaluate_segment(i, t - starts_(i), derivative);
}

template <int Dim>
double PiecewisePolynomialT<Dim>::energy(int s) const noexcept {
  if (s < 0 || s > degree_) return 0.0;
  double total = 0.0;
  const int n = degree_;
  for (int seg = 0; seg < num_segments(); ++seg) {
    const double T = durations_(seg);
    const auto c = segment_coefficients(seg);
    // Q_ij = [i!/(i−s)!][j!/(j−s)!] T^(i+j−2s+1)/(i+j−2s+1)   (theory.md F.3)
    for (int i = s; i <= n; ++i) {
      for (int j = s; j <= n; ++j) {
        const int e = i + j - 2 * s + 1;
        const double q = falling_factorial(i, s) * falling_factorial(j, s) * std::pow(T, e) / e;
        total += q * c.row(i).dot(c.row(j));
      }
    }
  }
  return total;
}

template <int Dim>
void PiecewisePolynomialT<Dim>::set_durations(VectorCRef durations) {
  check_durations(durations, "durations");
  check_size(durations, durations_.size(), "durations");
  durations_ = durations;
  recompute_starts();
}

template <int Dim>
void PiecewisePolynomialT<Dim>::scale_time(double k) {
  check_positive(k, "k");
  durations_ *= k;
  recompute_starts();
  const double inv = 1.0 / k;
  for (int seg = 0; seg < num_segments(); ++seg) {
    double f = 1.0;
    for (int j = 0; j <= degree_; ++j) {
      coefficients_.row(static_cast<Index>(seg) * (degree_ + 1) + j) *= f;
      f *= inv;
    }
  }
}

template class PiecewisePolynomialT<1>;
template class PiecewisePolynomialT<3>;

}  // namespace trackmpc::multicopter
