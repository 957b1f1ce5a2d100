#include "trackmpc/multicopter/feasibility.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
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

// c ? x : y without a branch (bit masks): the conditions below are data-dependent, so a
// branch would be mispredicted often, and a misprediction costs more than the whole test.
inline double select(bool c, double x, double y) noexcept {
#if defined(__SSE4_1__)
  return c ? x : y;  // with blend instructions available (-march=native) GCC emits one
#else
  std::uint64_t ux, uy;
  std::memcpy(&ux, &x, sizeof ux);
  std::memcpy(&uy, &y, sizeof uy);
  const std::uint64_t m = std::uint64_t{0} - static_cast<std::uint64_t>(c);
  const std::uint64_t r = (ux & m) | (uy & ~m);
  double out;
  std::memcpy(&out, &r, sizeof out);
  return out;
#endif
}

// Everything the recursion needs, computed once per primitive (theory F.1 steps 1–5).
struct InputProblem {
  double alpha[3], beta[3], gamma[3], a0[3];
  double beta_2[3], alpha_6[3], alpha_2[3];  // β/2, α/6, α/2: polynomial coefficients
  double g[3];
  double f_min2, f_max2, omega_max2, min_section;
  // Interior extrema of each thrust component f_k = a_k − g_k: at the roots of the jerk j_k
  // in (0, T). Their times and values do not depend on the section, so they are computed once.
  double extremum_t[3][2], extremum_f[3][2];  // unused slots: t = −1
  // Vertex of the jerk parabola j_k (where j_k² may peak inside a section) and j_k² there.
  double vertex_t[3], vertex_j2[3];

  double acc(int k, double t) const noexcept {
    return a0[k] + t * (gamma[k] + t * (beta_2[k] + t * alpha_6[k]));
  }
  double jerk(int k, double t) const noexcept { return gamma[k] + t * (beta[k] + alpha_2[k] * t); }
};

// The exact thrust vector and jerk at one time, shared by the two sections meeting there.
struct Point {
  double t;
  double f[3];  // thrust vector s̈ − g
  double j[3];  // jerk
};

// Exact thrust and body rate at p.t (F.1 step 2 plus this library's exact rate check).
inline InputFeasibility evaluate_point(const InputProblem& P, Point& p) noexcept {
  double f2 = 0.0, j2 = 0.0, fj = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double fk = P.acc(k, p.t) - P.g[k];
    const double jk = P.jerk(k, p.t);
    p.f[k] = fk;
    p.j[k] = jk;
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

// One section [a.t, b.t] whose end points have been evaluated (and passed) already.
InputFeasibility check_section(const InputProblem& P, const Point& a, const Point& b) noexcept {
  // Step 1 (after the exact end checks: see the header).
  if (b.t - a.t < P.min_section) return InputFeasibility::Indeterminable;

  // Step 3: per-axis bounds of the thrust vector f_k = a_k − g_k over [t1, t2].
  double f_lo2 = 0.0, f_hi2 = 0.0, j_max2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    double lo = std::min(a.f[k], b.f[k]), hi = std::max(a.f[k], b.f[k]);
    // Both slots always hold a time (−1 when unused, never inside a section). The tests are
    // combined with & (not &&) and feed select/min/max, so they compile without branches.
    for (int i = 0; i < 2; ++i) {
      const double te = P.extremum_t[k][i];
      const bool inside = (te > a.t) & (te < b.t);
      const double v = P.extremum_f[k][i];
      lo = std::min(lo, select(inside, v, lo));
      hi = std::max(hi, select(inside, v, hi));
    }
    const double lo2 = lo * lo, hi2 = hi * hi;
    const double big2 = std::max(lo2, hi2);
    // f_k reaches ±√big2 inside the section, so f ≥ |f_k| exceeds f_max there: exact.
    if (big2 > P.f_max2) return InputFeasibility::InfeasibleThrustHigh;
    f_lo2 += select((lo > 0.0) | (hi < 0.0), std::min(lo2, hi2), 0.0);  // no sign change
    f_hi2 += big2;
    double jm = std::max(a.j[k] * a.j[k], b.j[k] * b.j[k]);
    const bool vertex_inside = (P.vertex_t[k] > a.t) & (P.vertex_t[k] < b.t);
    jm = std::max(jm, select(vertex_inside, P.vertex_j2[k], 0.0));  // jm >= 0
    j_max2 += jm;
  }
  // Step 5: the whole section outside the thrust limits.
  if (f_hi2 < P.f_min2) return InputFeasibility::InfeasibleThrustLow;
  if (f_lo2 > P.f_max2) return InputFeasibility::InfeasibleThrustHigh;
  // Step 4: ω̄² = j_max²/f_lo² bounds ω1² + ω2² = (‖j‖² − ḟ²)/f² ≤ ‖j‖²/f².
  if ((f_lo2 >= P.f_min2) & (f_hi2 <= P.f_max2) & (j_max2 <= P.omega_max2 * f_lo2)) {
    return InputFeasibility::Feasible;
  }
  // Split at the midpoint: first half, then second half (F.1 step 5).
  Point m;
  m.t = 0.5 * (a.t + b.t);
  InputFeasibility r = evaluate_point(P, m);
  if (r != InputFeasibility::Feasible) return r;
  r = check_section(P, a, m);
  if (r != InputFeasibility::Feasible) return r;
  return check_section(P, m, b);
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
    P.beta_2[k] = 0.5 * P.beta[k];
    P.alpha_6[k] = P.alpha[k] * (1.0 / 6.0);
    P.alpha_2[k] = 0.5 * P.alpha[k];
  }
  for (int k = 0; k < 3; ++k) {
    // Roots of j_k(t) = A t² + B t + C (A = α/2): the extrema of the thrust component f_k.
    // Stable form q = −(B + sign(B)√disc)/2, roots q/A and C/q; their mean is the parabola's
    // vertex, where j_k² can peak inside a section only if j_k changes sign (real roots).
    const double A = 0.5 * P.alpha[k], B = P.beta[k], C = P.gamma[k];
    // Whether the roots are real is data-dependent: computed without branching on it (the
    // square root of a clamped discriminant; unused values are masked by select()).
    int n = 0;
    P.vertex_t[k] = -1.0;  // never inside a section
    P.vertex_j2[k] = 0.0;
    double r[2] = {-1.0, -1.0};
    if (A != 0.0) {
      const double disc = B * B - 4.0 * A * C;
      const bool real = disc >= 0.0;
      const double q = -0.5 * (B + std::copysign(std::sqrt(select(real, disc, 0.0)), B));
      if (q != 0.0) {
        // q/A and C/q with one division: both over the common denominator qA.
        const double inv_qa = 1.0 / (q * A);
        r[0] = q * q * inv_qa;
        r[1] = C * A * inv_qa;
      } else {  // B = 0 and C = 0: a double root at 0
        r[0] = r[1] = 0.0;
      }
      const double tv = 0.5 * (r[0] + r[1]);
      const double jv = P.jerk(k, tv);
      P.vertex_t[k] = select(real, tv, -1.0);
      P.vertex_j2[k] = select(real, jv * jv, 0.0);
      n = real ? 2 : 0;
    } else if (B != 0.0) {
      r[0] = -C / B;
      n = 1;
    }
    for (int i = 0; i < 2; ++i) {
      // r[i] is finite or ±inf/NaN when unused; then use is false and the values are masked.
      const bool use = (i < n) & (r[i] > 0.0) & (r[i] < T);
      P.extremum_t[k][i] = select(use, r[i], -1.0);
      P.extremum_f[k][i] = select(use, P.acc(k, r[i]) - P.g[k], 0.0);
    }
  }
  P.f_min2 = vehicle_.f_min * vehicle_.f_min;
  P.f_max2 = vehicle_.f_max * vehicle_.f_max;
  P.omega_max2 = vehicle_.omega_max * vehicle_.omega_max;
  P.min_section = min_section_;
  Point a, b;
  a.t = 0.0;
  b.t = T;
  InputFeasibility r = evaluate_point(P, a);
  if (r != InputFeasibility::Feasible) return r;
  r = evaluate_point(P, b);
  if (r != InputFeasibility::Feasible) return r;
  return check_section(P, a, b);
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
