#include "trackmpc/multicopter/polynomial_collision.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace trackmpc::multicopter {
namespace {

constexpr int kMaxCoeffs = 24;  // degree ≤ 23
constexpr int kMaxDepth = 48;

template <int D>
struct Piece {
  std::array<std::array<double, kMaxCoeffs>, D> b;
  double u0, u1;
  int depth;
};

enum class Decision { Clear, ViolationLeft, ViolationRight, Grazing, Undecided };

double binomial(int n, int k) {
  double r = 1.0;
  for (int j = 1; j <= k; ++j) r = r * (n - k + j) / j;
  return r;
}

// Bernstein coefficients on [0, T] of Σ_k c_k τ^k (degree n): with a_k = c_k T^k,
// b_i = Σ_{k ≤ i} C(i,k)/C(n,k) a_k.
void to_bernstein(const double* c, int n, double T, double* b) {
  double a[kMaxCoeffs];
  double p = 1.0;
  for (int k = 0; k <= n; ++k) {
    a[k] = c[k] * p;
    p *= T;
  }
  for (int i = 0; i <= n; ++i) {
    double s = 0.0;
    for (int k = 0; k <= i; ++k) s += binomial(i, k) / binomial(n, k) * a[k];
    b[i] = s;
  }
}

// de Casteljau at u = 1/2: left and right halves.
void split(const double* b, int n, double* left, double* right) {
  double w[kMaxCoeffs];
  for (int i = 0; i <= n; ++i) w[i] = b[i];
  for (int r = 0; r <= n; ++r) {
    left[r] = w[0];
    right[n - r] = w[n - r];
    for (int i = 0; i < n - r; ++i) w[i] = 0.5 * (w[i] + w[i + 1]);
  }
}

// Depth-first subdivision of every segment in time order. `init(seg, piece)` fills the Bernstein
// coefficients of a segment; `classify(piece, n)` decides a piece. Stops at the first violation.
template <int D, class Init, class Classify>
CollisionResult subdivide(const PiecewisePolynomial& tr, const CollisionCheckSettings& settings,
                          Init&& init, Classify&& classify) noexcept {
  CollisionResult res;
  const int n = tr.degree();
  if (tr.empty() || n + 1 > kMaxCoeffs || !tr.coefficients().allFinite() ||
      !(settings.tolerance >= 0.0) || settings.max_depth < 0) {
    res.status = Status::InvalidInput;
    return res;
  }
  const int max_depth = std::min(settings.max_depth, kMaxDepth);
  std::array<Piece<D>, kMaxDepth + 2> stack;
  bool grazing = false;
  double grazing_time = 0.0;
  for (int seg = 0; seg < tr.num_segments(); ++seg) {
    const double t0 = tr.start_time(seg), T = tr.duration(seg);
    int top = 0;
    init(seg, stack[0]);
    stack[0].u0 = 0.0;
    stack[0].u1 = 1.0;
    stack[0].depth = 0;
    top = 1;
    while (top > 0) {
      Piece<D> piece = stack[--top];
      const Decision d = classify(piece, n);
      if (d == Decision::Clear) continue;
      if (d == Decision::ViolationLeft || d == Decision::ViolationRight) {
        res.status = Status::Ok;
        res.free = false;
        res.violation_found = true;
        res.time = t0 + T * (d == Decision::ViolationLeft ? piece.u0 : piece.u1);
        return res;
      }
      if (d == Decision::Grazing || piece.depth >= max_depth) {
        if (!grazing) grazing_time = t0 + T * 0.5 * (piece.u0 + piece.u1);
        grazing = true;
        continue;
      }
      // Push the right half first so that the left half (earlier in time) is examined first.
      Piece<D>& right = stack[top];
      Piece<D>& left = stack[top + 1];
      for (int a = 0; a < D; ++a) split(piece.b[a].data(), n, left.b[a].data(), right.b[a].data());
      const double um = 0.5 * (piece.u0 + piece.u1);
      right.u0 = um;
      right.u1 = piece.u1;
      left.u0 = piece.u0;
      left.u1 = um;
      right.depth = left.depth = piece.depth + 1;
      top += 2;
    }
  }
  res.status = Status::Ok;
  res.free = !grazing;
  res.time = grazing ? grazing_time : 0.0;
  return res;
}

}  // namespace

CollisionResult check_half_space(const PiecewisePolynomial& trajectory, const Vector3& normal,
                                 double offset, const CollisionCheckSettings& settings) noexcept {
  if (!normal.allFinite() || !std::isfinite(offset) || normal.norm() == 0.0) {
    CollisionResult r;
    r.status = Status::InvalidInput;
    return r;
  }
  const int n = trajectory.degree();
  auto init = [&](int seg, Piece<1>& piece) {
    // g(τ) = normalᵀp(τ) − offset; Σ_i B_i = 1 moves the offset into every coefficient.
    double c[kMaxCoeffs];
    const auto coeffs = trajectory.segment_coefficients(seg);
    for (int k = 0; k <= n; ++k) c[k] = coeffs.row(k).dot(normal.transpose());
    to_bernstein(c, n, trajectory.duration(seg), piece.b[0].data());
    for (int k = 0; k <= n; ++k) piece.b[0][k] -= offset;
  };
  const double tol = settings.tolerance;
  auto classify = [tol](const Piece<1>& piece, int deg) {
    const auto& b = piece.b[0];
    const double hull_max = *std::max_element(b.begin(), b.begin() + deg + 1);
    if (hull_max <= 0.0) return Decision::Clear;
    if (b[0] > 0.0) return Decision::ViolationLeft;
    if (b[deg] > 0.0) return Decision::ViolationRight;
    // The ends are ≤ 0 and the true maximum ≤ hull_max: within the tolerance the piece grazes
    // the plane (not certified free, no violating point to report).
    if (hull_max <= tol) return Decision::Grazing;
    return Decision::Undecided;
  };
  return subdivide<1>(trajectory, settings, init, classify);
}

CollisionResult check_inside_box(const PiecewisePolynomial& trajectory, const Vector3& lower,
                                 const Vector3& upper,
                                 const CollisionCheckSettings& settings) noexcept {
  CollisionResult out;
  if (!lower.allFinite() || !upper.allFinite() || (lower.array() > upper.array()).any()) {
    out.status = Status::InvalidInput;
    return out;
  }
  out.status = Status::Ok;
  out.free = true;
  bool any_violation = false;
  for (int a = 0; a < 3; ++a) {
    for (int side = 0; side < 2; ++side) {
      Vector3 nrm = Vector3::Zero();
      nrm(a) = side == 0 ? 1.0 : -1.0;
      const double off = side == 0 ? upper(a) : -lower(a);
      const CollisionResult r = check_half_space(trajectory, nrm, off, settings);
      if (r.status != Status::Ok) return r;
      if (r.violation_found) {
        if (!any_violation || r.time < out.time) out.time = r.time;
        any_violation = true;
        out.violation_found = true;
        out.free = false;
      } else if (!r.free) {
        out.free = false;
        if (!any_violation) out.time = r.time;
      }
    }
  }
  return out;
}

CollisionResult check_outside_box(const PiecewisePolynomial& trajectory, const Vector3& lower,
                                  const Vector3& upper,
                                  const CollisionCheckSettings& settings) noexcept {
  if (!lower.allFinite() || !upper.allFinite() || (lower.array() > upper.array()).any()) {
    CollisionResult r;
    r.status = Status::InvalidInput;
    return r;
  }
  const int n = trajectory.degree();
  auto init = [&](int seg, Piece<3>& piece) {
    const auto coeffs = trajectory.segment_coefficients(seg);
    for (int a = 0; a < 3; ++a) {
      double c[kMaxCoeffs];
      for (int k = 0; k <= n; ++k) c[k] = coeffs(k, a);
      to_bernstein(c, n, trajectory.duration(seg), piece.b[a].data());
    }
  };
  const double tol = settings.tolerance;
  auto inside = [&](const Piece<3>& piece, int idx) {
    for (int a = 0; a < 3; ++a) {
      const double v = piece.b[a][idx];
      if (v < lower(a) || v > upper(a)) return false;
    }
    return true;
  };
  auto classify = [&](const Piece<3>& piece, int deg) {
    double width = 0.0;
    for (int a = 0; a < 3; ++a) {
      const auto& b = piece.b[a];
      const double lo = *std::min_element(b.begin(), b.begin() + deg + 1);
      const double hi = *std::max_element(b.begin(), b.begin() + deg + 1);
      if (hi < lower(a) || lo > upper(a)) return Decision::Clear;  // separating axis
      width = std::max(width, hi - lo);
    }
    if (inside(piece, 0)) return Decision::ViolationLeft;
    if (inside(piece, deg)) return Decision::ViolationRight;
    // A sub-arc whose bounding box is this small and still overlaps the box grazes it.
    if (width <= tol) return Decision::Grazing;
    return Decision::Undecided;
  };
  return subdivide<3>(trajectory, settings, init, classify);
}

CollisionResult check_half_space(const PiecewisePolynomial& trajectory, const HalfSpace& half_space,
                                 const CollisionCheckSettings& settings) noexcept {
  return check_half_space(trajectory, -half_space.normal, -half_space.normal.dot(half_space.point),
                          settings);
}

CollisionResult check_inside_box(const PiecewisePolynomial& trajectory, const Box& box,
                                 const CollisionCheckSettings& settings) noexcept {
  return check_inside_box(trajectory, box.lower, box.upper, settings);
}

CollisionResult check_outside_box(const PiecewisePolynomial& trajectory, const Box& box,
                                  const CollisionCheckSettings& settings) noexcept {
  return check_outside_box(trajectory, box.lower, box.upper, settings);
}

}  // namespace trackmpc::multicopter
