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

// The three axes are held in four lanes (the fourth all zeros: no thrust, no jerk, no roots,
// so it adds nothing to any bound) and every per-axis step is a loop over the four lanes
// without branches, which the compiler turns into vector instructions. Sums over the axes are
// written out in axis order, so the bounds are the same numbers as axis-by-axis code.
constexpr int kLanes = 4;

// Everything the recursion needs, computed once per primitive (theory F.1 steps 1–5).
struct InputProblem {
  alignas(32) double gamma[kLanes], a0g[kLanes];  // a0g = a0 − g: f_k(0)
  alignas(32) double beta[kLanes], beta_2[kLanes], alpha_6[kLanes], alpha_2[kLanes];
  // Interior extrema of each thrust component f_k = a_k − g_k: at the roots of the jerk j_k
  // in (0, T). Their times and values do not depend on the section, so they are computed once.
  alignas(32) double extremum_t[2][kLanes], extremum_f[2][kLanes];  // unused slots: t = −1
  // Vertex of the jerk parabola j_k (where j_k² may peak inside a section) and j_k² there.
  alignas(32) double vertex_t[kLanes], vertex_j2[kLanes];
  double f_min2, f_max2, omega_max2, min_section;

  double thrust(int k, double t) const noexcept {  // f_k(t) = a_k(t) − g_k
    return a0g[k] + t * (gamma[k] + t * (beta_2[k] + t * alpha_6[k]));
  }
  double jerk(int k, double t) const noexcept { return gamma[k] + t * (beta[k] + alpha_2[k] * t); }
};

// The exact thrust vector and jerk at one time, shared by the two sections meeting there.
struct Point {
  alignas(32) double f[kLanes];  // thrust vector s̈ − g
  alignas(32) double j[kLanes];  // jerk
  double t;
};

// Exact thrust and body rate at p.t (F.1 step 2 plus this library's exact rate check).
inline InputFeasibility evaluate_point(const InputProblem& P, Point& p) noexcept {
  alignas(32) double ff[kLanes], jj[kLanes], fj[kLanes];
  for (int k = 0; k < kLanes; ++k) {
    const double fk = P.thrust(k, p.t);
    const double jk = P.jerk(k, p.t);
    p.f[k] = fk;
    p.j[k] = jk;
    ff[k] = fk * fk;
    jj[k] = jk * jk;
    fj[k] = fk * jk;
  }
  const double f2 = ff[0] + ff[1] + ff[2];
  if (f2 > P.f_max2) return InputFeasibility::InfeasibleThrustHigh;
  if (f2 < P.f_min2) return InputFeasibility::InfeasibleThrustLow;
  const double j2 = jj[0] + jj[1] + jj[2], fjs = fj[0] + fj[1] + fj[2];
  // |ω_xy|² = (‖j‖² − (z·j)²)/f² = (‖j‖² f² − (f·j)²)/f⁴ (F.2 with z = f/‖f‖).
  if (f2 > 0.0 && j2 * f2 - fjs * fjs > P.omega_max2 * f2 * f2) {
    return InputFeasibility::InfeasibleRates;
  }
  return InputFeasibility::Feasible;
}

// One section [a.t, b.t] whose end points have been evaluated (and passed) already.
InputFeasibility check_section(const InputProblem& P, const Point& a, const Point& b) noexcept {
  // Step 1 (after the exact end checks: see the header).
  if (b.t - a.t < P.min_section) return InputFeasibility::Indeterminable;

  // Step 3: per-axis bounds of the thrust vector f_k = a_k − g_k over [t1, t2].
  alignas(32) double lo2v[kLanes], big2v[kLanes], jmv[kLanes];
  const double t1 = a.t, t2 = b.t;
  for (int k = 0; k < kLanes; ++k) {
    double lo = std::min(a.f[k], b.f[k]), hi = std::max(a.f[k], b.f[k]);
    // Both slots always hold a time (−1 when unused, never inside a section). The tests are
    // combined with & (not &&) and feed select/min/max, so they compile without branches.
    for (int i = 0; i < 2; ++i) {
      const double te = P.extremum_t[i][k];
      const bool inside = (te > t1) & (te < t2);
      const double v = P.extremum_f[i][k];
      lo = std::min(lo, select(inside, v, lo));
      hi = std::max(hi, select(inside, v, hi));
    }
    const double lo2 = lo * lo, hi2 = hi * hi;
    big2v[k] = std::max(lo2, hi2);
    lo2v[k] = select((lo > 0.0) | (hi < 0.0), std::min(lo2, hi2), 0.0);  // no sign change
    double jm = std::max(a.j[k] * a.j[k], b.j[k] * b.j[k]);
    const bool vertex_inside = (P.vertex_t[k] > t1) & (P.vertex_t[k] < t2);
    jmv[k] = std::max(jm, select(vertex_inside, P.vertex_j2[k], 0.0));  // jm >= 0
  }
  // f_k reaches ±√big2 inside the section, so f ≥ |f_k| exceeds f_max there: exact.
  if (std::max(std::max(big2v[0], big2v[1]), big2v[2]) > P.f_max2) {
    return InputFeasibility::InfeasibleThrustHigh;
  }
  const double f_lo2 = lo2v[0] + lo2v[1] + lo2v[2];
  const double f_hi2 = big2v[0] + big2v[1] + big2v[2];
  const double j_max2 = jmv[0] + jmv[1] + jmv[2];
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

// Roots of j_k(t) = A t² + B t + C (A = α/2) in (0, T): the extrema of the thrust component
// f_k, and the vertex of the parabola, where j_k² can peak inside a section only if j_k
// changes sign (real roots). Stable form q = −(B + sign(B)√disc)/2, roots q/A and C/q (one
// division: both over the common denominator qA); for A = 0 the root of the line, −C/B. Whether
// the roots are real, and which case applies, is data-dependent: everything is computed and
// the unused values are masked by select(), without branches.
void jerk_roots(InputProblem& P, double T) noexcept {
  P.vertex_t[3] = P.extremum_t[0][3] = P.extremum_t[1][3] = -1.0;  // the empty fourth lane
  P.vertex_j2[3] = P.extremum_f[0][3] = P.extremum_f[1][3] = 0.0;
  for (int k = 0; k < 3; ++k) {  // scalar code (the compiler does not vectorise it)
    const double A = P.alpha_2[k], B = P.beta[k], C = P.gamma[k];
    const bool quadratic = A != 0.0, linear = !quadratic & (B != 0.0);
    const double disc = B * B - 4.0 * A * C;
    const bool real = quadratic & (disc >= 0.0);
    const double q = -0.5 * (B + std::copysign(std::sqrt(select(real, disc, 0.0)), B));
    // q = 0 (B = C = 0): a double root at 0. Denominators that would be 0 are replaced by 1
    // and their quotients masked.
    const bool q_zero = q == 0.0;
    const double inv = 1.0 / select(quadratic, select(q_zero, 1.0, q * A), select(linear, B, 1.0));
    const double r0 = select(quadratic, select(q_zero, 0.0, q * q * inv), -C * inv);
    const double r1 = select(q_zero, 0.0, C * A * inv);
    const double tv = 0.5 * (r0 + r1);
    const double jv = P.jerk(k, tv);
    P.vertex_t[k] = select(real, tv, -1.0);  // −1: never inside a section
    P.vertex_j2[k] = select(real, jv * jv, 0.0);
    const bool use0 = (real | linear) & (r0 > 0.0) & (r0 < T);
    const bool use1 = real & (r1 > 0.0) & (r1 < T);
    P.extremum_t[0][k] = select(use0, r0, -1.0);
    P.extremum_f[0][k] = select(use0, P.thrust(k, r0), 0.0);
    P.extremum_t[1][k] = select(use1, r1, -1.0);
    P.extremum_f[1][k] = select(use1, P.thrust(k, r1), 0.0);
  }
}

}  // namespace

InputFeasibility FeasibilityChecker::check_input(const MotionPrimitive& primitive) const noexcept {
  if (!primitive.valid()) return InputFeasibility::Indeterminable;
  InputProblem P;
  const double T = primitive.duration();
  for (int k = 0; k < 3; ++k) {
    const double alpha = primitive.alpha()[k];
    P.beta[k] = primitive.beta()[k];
    P.gamma[k] = primitive.gamma()[k];
    P.a0g[k] = primitive.initial_acceleration()[k] - vehicle_.gravity[k];
    P.beta_2[k] = 0.5 * P.beta[k];
    P.alpha_6[k] = alpha * (1.0 / 6.0);
    P.alpha_2[k] = 0.5 * alpha;
  }
  P.beta[3] = P.gamma[3] = P.a0g[3] = P.beta_2[3] = P.alpha_6[3] = P.alpha_2[3] = 0.0;
  jerk_roots(P, T);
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
