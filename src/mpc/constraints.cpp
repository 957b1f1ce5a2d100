#include "trackmpc/mpc/constraints.hpp"

#include <sstream>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/sets/polyhedron.hpp"

namespace trackmpc::mpc {

Constraints Constraints::box(const Vector& x_min, const Vector& x_max, const Vector& u_min,
                             const Vector& u_max) {
  Constraints z;
  z.x_min = x_min;
  z.x_max = x_max;
  z.u_min = u_min;
  z.u_max = u_max;
  z.H_x = Matrix::Zero(0, x_min.size());
  z.H_u = Matrix::Zero(0, u_min.size());
  z.h = Vector::Zero(0);
  return z;
}

Constraints Constraints::symmetric_box(Index n, double x_max, Index m, double u_max) {
  return box(Vector::Constant(n, -x_max), Vector::Constant(n, x_max), Vector::Constant(m, -u_max),
             Vector::Constant(m, u_max));
}

Vector Constraints::center_point() const {
  if (center.size() == n() + m()) return center;
  return Vector::Zero(n() + m());
}

bool Constraints::is_empty() const {
  Matrix H_z;
  Vector h_z;
  stacked(H_z, h_z);
  return sets::Polyhedron(H_z, h_z).is_empty();
}

void Constraints::validate(Index n_expected, Index m_expected) const {
  check_size(x_min, n_expected, "constraints.x_min");
  check_size(x_max, n_expected, "constraints.x_max");
  check_size(u_min, m_expected, "constraints.u_min");
  check_size(u_max, m_expected, "constraints.u_max");
  check_finite(x_min, "constraints.x_min");
  check_finite(x_max, "constraints.x_max");
  check_finite(u_min, "constraints.u_min");
  check_finite(u_max, "constraints.u_max");
  const Index q = h.size();
  if (H_x.size() != 0 || H_u.size() != 0 || q != 0) {
    check_shape(H_x, q, n_expected, "constraints.H_x");
    check_shape(H_u, q, m_expected, "constraints.H_u");
    check_finite(H_x, "constraints.H_x");
    check_finite(H_u, "constraints.H_u");
    check_finite(h, "constraints.h");
  }
  auto box_check = [](const Vector& lo, const Vector& hi, const char* name) {
    for (Index i = 0; i < lo.size(); ++i) {
      if (!(lo(i) < hi(i))) {
        std::ostringstream os;
        os << (lo(i) > hi(i) ? "the constraint set is empty: " : "no interior: ")
           << "expected lower < upper bound, got [" << lo(i) << ", " << hi(i) << "] at index " << i;
        throw InvalidArgument(name, os.str());
      }
    }
  };
  box_check(x_min, x_max, "constraints.x_min/x_max");
  box_check(u_min, u_max, "constraints.u_min/u_max");
  if (center.size() != 0) {
    check_size(center, n_expected + m_expected, "constraints.center");
    check_finite(center, "constraints.center");
  }
  const Vector c = center_point();
  const char* who = center.size() != 0 ? "constraints.center" : "constraints";
  // An empty Z is said as such, not as a misplaced centre (the point test below would fail for
  // any centre); the LP runs only when the point test has failed.
  auto throw_outside = [&](std::ostringstream& os) {
    if (center.size() == 0) {
      if (is_empty()) {
        throw InvalidArgument("constraints",
                              "the constraint set Z is empty: no (x, u) satisfies the bounds and "
                              "the polytope rows together");
      }
      os << "; shift the coordinates so that Z contains the origin in its interior (C++/Python: "
            "or set Constraints::center to an interior point)";
    }
    throw InvalidArgument(who, os.str());
  };
  const std::string point = center.size() != 0 ? "the given center" : "(x,u) = (0,0)";
  for (Index i = 0; i < n_expected; ++i) {
    if (!(x_min(i) < c(i) && c(i) < x_max(i))) {
      std::ostringstream os;
      os << point << " must lie strictly inside Z (the seed assumes (0,0) ∈ Z and Z_s is "
         << "scaled about it): x[" << i << "] = " << c(i) << " is not in (" << x_min(i) << ", "
         << x_max(i) << ")";
      throw_outside(os);
    }
  }
  for (Index i = 0; i < m_expected; ++i) {
    const double ci = c(n_expected + i);
    if (!(u_min(i) < ci && ci < u_max(i))) {
      std::ostringstream os;
      os << point << " must lie strictly inside Z: u[" << i << "] = " << ci << " is not in ("
         << u_min(i) << ", " << u_max(i) << ")";
      throw_outside(os);
    }
  }
  if (q > 0) {
    const Vector s = h - H_x * c.head(n_expected) - H_u * c.tail(m_expected);
    for (Index i = 0; i < q; ++i) {
      if (!(s(i) > 0.0)) {
        std::ostringstream os;
        os << point << " must lie strictly inside Z: polytope row " << i << " has slack " << s(i)
           << " (expected > 0)";
        throw_outside(os);
      }
    }
  }
}

void Constraints::stacked(Matrix& H_z, Vector& h_z) const {
  const Index nn = n(), mm = m(), q = n_general();
  H_z = Matrix::Zero(n_rows(), nn + mm);
  h_z = Vector::Zero(n_rows());
  H_z.block(0, 0, nn, nn).setIdentity();
  H_z.block(nn, 0, nn, nn) = -Matrix::Identity(nn, nn);
  H_z.block(2 * nn, nn, mm, mm).setIdentity();
  H_z.block(2 * nn + mm, nn, mm, mm) = -Matrix::Identity(mm, mm);
  h_z << x_max, -x_min, u_max, -u_min, Vector::Zero(q);
  if (q > 0) {
    H_z.block(2 * nn + 2 * mm, 0, q, nn) = H_x;
    H_z.block(2 * nn + 2 * mm, nn, q, mm) = H_u;
    h_z.tail(q) = h;
  }
}

Constraints Constraints::scaled(double lambda) const {
  if (!(lambda > 0.0 && lambda <= 1.0)) {
    throw InvalidArgument("lambda", "expected a value in (0, 1], got " + std::to_string(lambda));
  }
  const Vector c = center_point();
  Constraints s = *this;
  const Vector cx = c.head(n()), cu = c.tail(m());
  s.x_min = cx + lambda * (x_min - cx);
  s.x_max = cx + lambda * (x_max - cx);
  s.u_min = cu + lambda * (u_min - cu);
  s.u_max = cu + lambda * (u_max - cu);
  if (n_general() > 0) s.h = lambda * h + (1.0 - lambda) * (H_x * cx + H_u * cu);
  return s;
}

bool Constraints::contains(const Vector& x, const Vector& u, double tol) const {
  if (x.size() != n() || u.size() != m()) return false;
  for (Index i = 0; i < n(); ++i) {
    if (!(x(i) >= x_min(i) - tol && x(i) <= x_max(i) + tol)) return false;
  }
  for (Index i = 0; i < m(); ++i) {
    if (!(u(i) >= u_min(i) - tol && u(i) <= u_max(i) + tol)) return false;
  }
  if (n_general() > 0) {
    const Vector s = h - H_x * x - H_u * u;
    if (!(s.minCoeff() >= -tol)) return false;
  }
  return true;
}

}  // namespace trackmpc::mpc
