#include "trackmpc/multicopter/feasibility.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "multicopter/primitive_poly.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::multicopter {

const char* to_string(InputFeasibility verdict) noexcept {
  switch (verdict) {
    case InputFeasibility::Feasible: return "feasible";
    case InputFeasibility::InfeasibleThrustHigh: return "infeasible: thrust high";
    case InputFeasibility::InfeasibleThrustLow: return "infeasible: thrust low";
    case InputFeasibility::InfeasibleRates: return "infeasible: body rates";
    case InputFeasibility::Indeterminable: return "indeterminable";
  }
  return "unknown";
}

void thrust_and_rate(const MotionPrimitive& primitive, const Vector3& gravity, double t,
                     double& thrust, double& rate) noexcept {
  const Vector3 thrust_vector = primitive.acceleration(t) - gravity;
  const Vector3 j = primitive.jerk(t);
  thrust = thrust_vector.norm();
  if (!(thrust > 0.0)) {
    rate = std::numeric_limits<double>::infinity();
    return;
  }
  const Vector3 z = thrust_vector / thrust;
  rate = (j - z.dot(j) * z).norm() / thrust;
}

FeasibilityChecker::FeasibilityChecker(const Vehicle& vehicle, double min_section)
    : vehicle_(vehicle), min_section_(min_section) {
  vehicle.validate();
  if (!std::isfinite(min_section) || !(min_section > 0.0)) {
    throw InvalidArgument("min_section",
                          "expected a finite duration > 0 s, got " + std::to_string(min_section));
  }
}

namespace {

// Everything the recursion needs, computed once per primitive.
struct InputProblem {
  double alpha[3], beta[3], gamma[3], a0[3];
  double g[3];
  double f_min2, f_max2, omega_max2, min_section;
  // Roots of the jerk j_k (the acceleration's extrema) in (0, T) and the jerk's vertex.
  double jerk_root[3][2];
  int n_jerk_root[3];
  double vertex[3];
  bool has_vertex[3];

  double acc(int k, double t) const noexcept {
    return a0[k] + t * (gamma[k] + t * (0.5 * beta[k] + t * alpha[k] * (1.0 / 6.0)));
  }
  double jerk(int k, double t) const noexcept {
    return gamma[k] + t * (beta[k] + 0.5 * alpha[k] * t);
  }
};

// Exact thrust and body rate at time t (F.1 step 2 plus the rate check of this library).
// Writes the thrust vector and jerk for reuse.
inline InputFeasibility check_point(const InputProblem& P, double t, double* thrust_vector,
                                    double* jerk) noexcept {
  double f2 = 0.0, j2 = 0.0, fj = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double fk = P.acc(k, t) - P.g[k];
    const double jk = P.jerk(k, t);
    thrust_vector[k] = fk;
    jerk[k] = jk;
    f2 += fk * fk;
    j2 += jk * jk;
    fj += fk * jk;
  }
  if (f2 > P.f_max2) return InputFeasibility::InfeasibleThrustHigh;
  if (f2 < P.f_min2) return InputFeasibility::InfeasibleThrustLow;
  // |ω_xy|² = (‖j‖² − (z·j)²)/f² = (‖j‖² f² − (f·j)²)/f⁴ (F.2 with z = f/‖f‖).
  if (f2 > 0.0 && j2 * f2 - fj * fj > P.omega_max2 * f2 * f2) {
    return InputFeasibility::InfeasibleRates;
  }
  return InputFeasibility::Feasible;
}

InputFeasibility check_section(const InputProblem& P, double t1, double t2) noexcept {
  double f1[3], j1[3], f2v[3], j2v[3];
  InputFeasibility r = check_point(P, t1, f1, j1);
  if (r != InputFeasibility::Feasible) return r;
  r = check_point(P, t2, f2v, j2v);
  if (r != InputFeasibility::Feasible) return r;
  // Step 1 (after the exact end checks: see the header).
  if (t2 - t1 < P.min_section) return InputFeasibility::Indeterminable;

  // Step 3: per-axis bounds of the thrust vector f_k = a_k − g_k over [t1, t2].
  double f_lo2 = 0.0, f_hi2 = 0.0, j_max2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    double lo = std::min(f1[k], f2v[k]), hi = std::max(f1[k], f2v[k]);
    for (int i = 0; i < P.n_jerk_root[k]; ++i) {
      const double tr = P.jerk_root[k][i];
      if (tr > t1 && tr < t2) {
        const double v = P.acc(k, tr) - P.g[k];
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    const double lo2 = lo * lo, hi2 = hi * hi;
    const double big2 = std::max(lo2, hi2);
    // f_k reaches ±√big2 inside the section, so f ≥ |f_k| exceeds f_max: exact.
    if (big2 > P.f_max2) return InputFeasibility::InfeasibleThrustHigh;
    if (lo > 0.0 || hi < 0.0) f_lo2 += std::min(lo2, hi2);  // no sign change
    f_hi2 += big2;
    double jm = std::max(j1[k] * j1[k], j2v[k] * j2v[k]);
    if (P.has_vertex[k] && P.vertex[k] > t1 && P.vertex[k] < t2) {
      const double jv = P.jerk(k, P.vertex[k]);
      jm = std::max(jm, jv * jv);
    }
    j_max2 += jm;
  }
  // Step 5: the whole section outside the thrust limits.
  if (f_hi2 < P.f_min2) return InputFeasibility::InfeasibleThrustLow;
  if (f_lo2 > P.f_max2) return InputFeasibility::InfeasibleThrustHigh;
  // Step 4: ω̄² = j_max²/f_lo² bounds ω1² + ω2² = (‖j‖² − ḟ²)/f² ≤ ‖j‖²/f².
  const bool rates_ok = j_max2 <= P.omega_max2 * f_lo2;
  if (f_lo2 >= P.f_min2 && f_hi2 <= P.f_max2 && rates_ok) return InputFeasibility::Feasible;
  const double tm = 0.5 * (t1 + t2);
  r = check_section(P, t1, tm);
  if (r != InputFeasibility::Feasible) return r;
  return check_section(P, tm, t2);
}

}  // namespace

InputFeasibility FeasibilityChecker::check_input(const MotionPrimitive& primitive) const noexcept {
  if (!primitive.valid()) return InputFeasibility::Indeterminable;
  InputProblem P;
  const double T = primitive.duration();
  for (int k = 0; k < 3; ++k) {
    P.alpha[k] = primitive.alpha()[k];
    P.beta[k] = primitive.beta()[k];
    P.gamma[k] = primitive.gamma()[k];
    P.a0[k] = primitive.initial_acceleration()[k];
    P.g[k] = vehicle_.gravity[k];
    P.n_jerk_root[k] =
        detail::quadratic_roots(P.gamma[k], P.beta[k], 0.5 * P.alpha[k], 0.0, T, P.jerk_root[k]);
    P.has_vertex[k] = P.alpha[k] != 0.0;
    P.vertex[k] = P.has_vertex[k] ? -P.beta[k] / P.alpha[k] : 0.0;
  }
  P.f_min2 = vehicle_.f_min * vehicle_.f_min;
  P.f_max2 = vehicle_.f_max * vehicle_.f_max;
  P.omega_max2 = vehicle_.omega_max * vehicle_.omega_max;
  P.min_section = min_section_;
  return check_section(P, 0.0, T);
}

double max_speed(const MotionPrimitive& primitive) noexcept {
  if (!primitive.valid()) return std::numeric_limits<double>::quiet_NaN();
  // ‖v‖² = Σ_k v_k², v_k(t) = v0 + a0 t + γ t²/2 + β t³/6 + α t⁴/24.
  double c[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const double v[5] = {primitive.initial_velocity()[k], primitive.initial_acceleration()[k],
                         primitive.gamma()[k] / 2, primitive.beta()[k] / 6,
                         primitive.alpha()[k] / 24};
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j) c[i + j] += v[i] * v[j];
  }
  const double m = detail::max_on_interval(c, 8, 0.0, primitive.duration());
  return std::sqrt(std::max(m, 0.0));
}

bool FeasibilityChecker::check_velocity(const MotionPrimitive& primitive) const noexcept {
  if (!primitive.valid()) return false;
  if (vehicle_.v_max == 0.0) return true;
  return max_speed(primitive) <= vehicle_.v_max;
}

}  // namespace trackmpc::multicopter
