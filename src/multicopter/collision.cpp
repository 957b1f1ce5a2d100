#include "trackmpc/multicopter/collision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "multicopter/primitive_poly.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::multicopter {

namespace {
std::string vec_str(const Vector3& v) {
  return "(" + std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " + std::to_string(v[2]) +
         ")";
}
}  // namespace

void HalfSpace::validate(const char* name) const {
  if (!point.allFinite()) {
    throw InvalidArgument(std::string(name) + ".point",
                          "expected finite values, got " + vec_str(point));
  }
  if (!normal.allFinite() || !(normal.squaredNorm() > 0.0)) {
    throw InvalidArgument(std::string(name) + ".normal",
                          "expected a finite non-zero vector, got " + vec_str(normal));
  }
}

void Box::validate(const char* name) const {
  if (!lower.allFinite() || !upper.allFinite() || !(lower.array() <= upper.array()).all()) {
    throw InvalidArgument(std::string(name),
                          "expected finite lower <= upper elementwise, got lower = " +
                              vec_str(lower) + ", upper = " + vec_str(upper));
  }
}

void Environment::validate() const {
  for (std::size_t i = 0; i < half_spaces.size(); ++i) {
    half_spaces[i].validate(("Environment.half_spaces[" + std::to_string(i) + "]").c_str());
  }
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    obstacles[i].validate(("Environment.obstacles[" + std::to_string(i) + "]").c_str());
  }
  if (has_arena) {
    arena.validate("Environment.arena");
    if (!(arena.lower.array() < arena.upper.array()).all()) {
      throw InvalidArgument("Environment.arena",
                            "expected lower < upper (a box with an interior), got lower = " +
                                vec_str(arena.lower) + ", upper = " + vec_str(arena.upper));
    }
  }
}

const char* to_string(CollisionVerdict verdict) noexcept {
  switch (verdict) {
    case CollisionVerdict::Free: return "collision-free";
    case CollisionVerdict::HalfSpace: return "leaves a half-space";
    case CollisionVerdict::Arena: return "leaves the arena";
    case CollisionVerdict::Obstacle: return "hits an obstacle";
    case CollisionVerdict::InvalidPrimitive: return "invalid primitive";
  }
  return "unknown";
}

namespace {
// q(t) = nᵀ(s(t) − p): a quintic; its derivative nᵀṡ is the quartic of F.1 with coefficients
// nᵀ(v0, a0, γ/2, β/6, α/24).
inline void half_space_poly(const MotionPrimitive& primitive, const HalfSpace& h,
                            double* c) noexcept {
  for (int i = 0; i < 6; ++i) c[i] = 0.0;
  for (int k = 0; k < 3; ++k) {
    const auto ck = primitive.position_coefficients(k);
    const double n = h.normal[k];
    c[0] += n * (ck[0] - h.point[k]);
    for (int i = 1; i < 6; ++i) c[i] += n * ck[i];
  }
}
}  // namespace

double min_half_space_distance(const MotionPrimitive& primitive,
                               const HalfSpace& half_space) noexcept {
  if (!primitive.valid()) return std::numeric_limits<double>::quiet_NaN();
  double c[6];
  half_space_poly(primitive, half_space, c);
  return detail::min_on_interval(c, 5, 0.0, primitive.duration());
}

bool stays_in_half_space(const MotionPrimitive& primitive, const HalfSpace& half_space) noexcept {
  if (!primitive.valid()) return false;
  double c[6];
  half_space_poly(primitive, half_space, c);
  const double T = primitive.duration();
  // Bernstein enclosure: b_0 = q(0), b_5 = q(T) exact; all b_k > 0 proves q > 0 on [0, T].
  double b[6];
  detail::bernstein5(c, T, b);
  if (!(b[0] > 0.0) || !(b[5] > 0.0)) return false;  // an end on the wrong side (NaN -> false)
  if (b[1] > 0.0 && b[2] > 0.0 && b[3] > 0.0 && b[4] > 0.0) return true;
  return detail::min_on_interval(c, 5, 0.0, T) > 0.0;
}

bool stays_inside_box(const MotionPrimitive& primitive, const Box& box) noexcept {
  if (!primitive.valid()) return false;
  const double T = primitive.duration();
  for (int k = 0; k < 3; ++k) {
    const auto c = primitive.position_coefficients(k);
    double b[6];
    detail::bernstein5(c.data(), T, b);
    if (*std::min_element(b, b + 6) > box.lower[k] && *std::max_element(b, b + 6) < box.upper[k]) {
      continue;  // the convex hull is strictly inside on this axis
    }
    double crit[detail::kMaxDegree];
    const int nc = detail::critical_points(c.data(), 5, 0.0, T, crit);
    const double vT = detail::poly_eval(c.data(), 5, T);
    double lo = std::min(c[0], vT), hi = std::max(c[0], vT);
    for (int i = 0; i < nc; ++i) {
      const double v = detail::poly_eval(c.data(), 5, crit[i]);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (!(lo > box.lower[k]) || !(hi < box.upper[k])) return false;
  }
  return true;
}

namespace {
// Time where the monotone quintic c crosses `level` on [l, r] (value vl at l, vr at r, with
// level between them).
inline double crossing(const std::array<double, 6>& c, double level, double l, double r, double vl,
                       double vr) noexcept {
  if (vl == level) return l;
  if (vr == level) return r;
  double d[6] = {c[0] - level, c[1], c[2], c[3], c[4], c[5]};
  return detail::monotone_root(d, 5, l, r, vl - level);
}
}  // namespace

bool avoids_box(const MotionPrimitive& primitive, const Box& box) noexcept {
  if (!primitive.valid()) return false;
  if (!box.lower.allFinite() || !box.upper.allFinite()) return false;
  const double T = primitive.duration();
  std::array<double, 6> c[3];
  double lo[3], hi[3];
  // Quick exact accept: if on some axis the Bernstein hull of s_k misses [lo_k, hi_k], the
  // path never enters the box.
  for (int k = 0; k < 3; ++k) {
    c[k] = primitive.position_coefficients(k);
    lo[k] = box.lower[k] - 1e-9 * (1.0 + std::abs(box.lower[k]));
    hi[k] = box.upper[k] + 1e-9 * (1.0 + std::abs(box.upper[k]));
    double b[6];
    detail::bernstein5(c[k].data(), T, b);
    if (*std::min_element(b, b + 6) > hi[k] || *std::max_element(b, b + 6) < lo[k]) return true;
  }
  // Breakpoints: 0, T and every axis's extrema (at most 4 per axis).
  double bp[2 + 3 * 4];
  int nb = 0;
  bp[nb++] = 0.0;
  for (int k = 0; k < 3; ++k) nb += detail::critical_points(c[k].data(), 5, 0.0, T, bp + nb);
  bp[nb++] = T;
  for (int i = 2; i < nb - 1; ++i) {  // insertion sort of the (few) interior breakpoints
    const double x = bp[i];
    int j = i - 1;
    while (j >= 1 && bp[j] > x) {
      bp[j + 1] = bp[j];
      --j;
    }
    bp[j + 1] = x;
  }
  double v_left[3];
  for (int k = 0; k < 3; ++k) v_left[k] = c[k][0];
  for (int piece = 0; piece + 1 < nb; ++piece) {
    const double ta = bp[piece], tb = bp[piece + 1];
    double v_right[3];
    for (int k = 0; k < 3; ++k) v_right[k] = detail::poly_eval(c[k].data(), 5, tb);
    // Bounding box of the piece (every axis is monotone on it) against the box first.
    bool overlap = true;
    for (int k = 0; k < 3 && overlap; ++k) {
      overlap =
          std::min(v_left[k], v_right[k]) <= hi[k] && std::max(v_left[k], v_right[k]) >= lo[k];
    }
    if (overlap) {
      double t_in = ta, t_out = tb;
      for (int k = 0; k < 3; ++k) {
        const double a = v_left[k], b = v_right[k];
        double e, x;  // entry and exit time of axis k into [lo, hi] on this piece
        if (b >= a) {
          e = a >= lo[k] ? ta : crossing(c[k], lo[k], ta, tb, a, b);
          x = b <= hi[k] ? tb : crossing(c[k], hi[k], ta, tb, a, b);
        } else {
          e = a <= hi[k] ? ta : crossing(c[k], hi[k], ta, tb, a, b);
          x = b >= lo[k] ? tb : crossing(c[k], lo[k], ta, tb, a, b);
        }
        t_in = std::max(t_in, e);
        t_out = std::min(t_out, x);
      }
      if (t_in <= t_out) return false;
    }
    for (int k = 0; k < 3; ++k) v_left[k] = v_right[k];
  }
  return true;
}

CollisionVerdict check_collision(const MotionPrimitive& primitive,
                                 const Environment& environment) noexcept {
  if (!primitive.valid()) return CollisionVerdict::InvalidPrimitive;
  for (const HalfSpace& h : environment.half_spaces) {
    if (!stays_in_half_space(primitive, h)) return CollisionVerdict::HalfSpace;
  }
  if (environment.has_arena && !stays_inside_box(primitive, environment.arena)) {
    return CollisionVerdict::Arena;
  }
  for (const Box& b : environment.obstacles) {
    if (!avoids_box(primitive, b)) return CollisionVerdict::Obstacle;
  }
  return CollisionVerdict::Free;
}

}  // namespace trackmpc::multicopter
