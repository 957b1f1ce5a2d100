// Python bindings of flatness, piecewise polynomials, waypoint solves, time allocation and
// scaling, and the polynomial collision checks. Waypoints are K x 3 arrays (one per row) on the
// Python side; the C++ solvers take them as 3 x K columns.
#include "bind_multicopter_poly.hpp"

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>

#include "trackmpc/core/error.hpp"
#include "trackmpc/multicopter/flat_trajectory.hpp"
#include "trackmpc/multicopter/flatness.hpp"
#include "trackmpc/multicopter/piecewise_polynomial.hpp"
#include "trackmpc/multicopter/polynomial_collision.hpp"
#include "trackmpc/multicopter/time_allocation.hpp"
#include "trackmpc/multicopter/waypoints.hpp"

namespace trackmpc::python {
namespace py = pybind11;

namespace {

using namespace trackmpc::multicopter;
using RowMatrix3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

Eigen::Matrix3Xd columns_from_rows(const Matrix& w, const char* name) {
  if (w.cols() != 3) {
    throw DimensionError(name, "expected a Kx3 array (one waypoint per row), got " +
                                   std::to_string(w.rows()) + "x" + std::to_string(w.cols()));
  }
  return w.transpose();
}

void raise_on(Status s, const char* what) {
  if (s == Status::Ok || s == Status::Optimal) return;
  throw NumericalError(std::string(what) + ": " + to_string(s));
}

/// FlatTrajectory.sample(): the samples at rate_hz as a dict of numpy arrays.
py::dict sample_dict(const FlatTrajectory& tr, double rate, const Vehicle& v) {
  const auto s = tr.sample(rate, v);
  const Index n = s.time.size();
  Matrix pos(n, 3), vel(n, 3), acc(n, 3), rates(n, 3), alpha(n, 3), torque(n, 3), quat(n, 4);
  Vector yaw(n), thrust(n);
  std::vector<Status> status;
  for (Index k = 0; k < n; ++k) {
    const auto& o = s.outputs[static_cast<std::size_t>(k)];
    const auto& st = s.states[static_cast<std::size_t>(k)];
    pos.row(k) = o.position.transpose();
    vel.row(k) = o.velocity.transpose();
    acc.row(k) = o.acceleration.transpose();
    yaw(k) = o.yaw;
    thrust(k) = st.thrust;
    rates.row(k) = st.body_rates.transpose();
    alpha.row(k) = st.angular_acceleration.transpose();
    torque.row(k) = st.torque.transpose();
    quat.row(k) << st.quaternion.w(), st.quaternion.x(), st.quaternion.y(), st.quaternion.z();
    status.push_back(st.status);
  }
  py::dict d;
  d["time"] = s.time;
  d["position"] = pos;
  d["velocity"] = vel;
  d["acceleration"] = acc;
  d["yaw"] = yaw;
  d["thrust"] = thrust;
  d["body_rates"] = rates;
  d["angular_acceleration"] = alpha;
  d["torque"] = torque;
  d["quaternion"] = quat;
  d["status"] = status;
  return d;
}

template <int Dim>
void bind_pp(py::module_& m, const char* name, const char* doc) {
  using PP = PiecewisePolynomialT<Dim>;
  py::class_<PP>(m, name, doc)
      .def(py::init<>())
      .def(py::init([](const Vector& durations, const Matrix& coefficients) {
             using C = typename PP::Coefficients;
             if (coefficients.cols() != Dim) {
               throw DimensionError("coefficients", "expected " + std::to_string(Dim) +
                                                        " columns, got " +
                                                        std::to_string(coefficients.cols()));
             }
             const C c = coefficients;
             return PP(durations, c);
           }),
           py::arg("durations"), py::arg("coefficients"),
           "coefficients: (M*(degree+1)) x Dim, row i*(degree+1)+k = coefficient of tau^k.")
      .def_property_readonly("degree", &PP::degree)
      .def_property_readonly("num_segments", &PP::num_segments)
      .def_property_readonly("total_duration", &PP::total_duration)
      .def_property_readonly("durations", [](const PP& p) { return Vector(p.durations()); })
      .def_property_readonly("coefficients",
                             [](const PP& p) -> py::object {
                               if constexpr (Dim == 1) {
                                 return py::cast(Vector(p.coefficients()));
                               } else {
                                 return py::cast(Matrix(p.coefficients()));
                               }
                             })
      .def("start_time", &PP::start_time, py::arg("i"))
      .def("segment_index", &PP::segment_index, py::arg("t"))
      .def(
          "evaluate",
          [](const PP& p, double t, int derivative) -> py::object {
            const auto v = p.evaluate(t, derivative);
            if constexpr (Dim == 1) {
              return py::float_(v(0));
            } else {
              return py::cast(Vector3(v));
            }
          },
          py::arg("t"), py::arg("derivative") = 0,
          "The derivative-th derivative at time t (clamped to [0, total_duration]).")
      .def(
          "evaluate_many",
          [](const PP& p, const Vector& t, int derivative) -> py::object {
            Matrix out(t.size(), Dim);
            for (Index k = 0; k < t.size(); ++k)
              out.row(k) = p.evaluate(t(k), derivative).transpose();
            if constexpr (Dim == 1) {
              return py::cast(Vector(out.col(0)));
            } else {
              return py::cast(out);
            }
          },
          py::arg("t"), py::arg("derivative") = 0, "Evaluates at every time of t: len(t) x Dim.")
      .def("energy", &PP::energy, py::arg("s"), "Integral of |p^(s)|^2 in closed form.")
      .def("scale_time", &PP::scale_time, py::arg("k"), "T -> kT (d-th derivative / k^d).");
}

/// Flat outputs, the flat state and the flatness map.
void bind_flatness(py::module_& m) {
  py::class_<FlatOutput>(m, "FlatOutput", "Flat outputs (position..snap, yaw..yaw acceleration).")
      .def(py::init<>())
      .def(py::init([](const Vector3& p, const Vector3& v, const Vector3& a, const Vector3& j,
                       const Vector3& s, double yaw, double yaw_rate, double yaw_acc) {
             return FlatOutput{p, v, a, j, s, yaw, yaw_rate, yaw_acc};
           }),
           py::arg("position") = Vector3::Zero(), py::arg("velocity") = Vector3::Zero(),
           py::arg("acceleration") = Vector3::Zero(), py::arg("jerk") = Vector3::Zero(),
           py::arg("snap") = Vector3::Zero(), py::arg("yaw") = 0.0, py::arg("yaw_rate") = 0.0,
           py::arg("yaw_acceleration") = 0.0)
      .def_readwrite("position", &FlatOutput::position)
      .def_readwrite("velocity", &FlatOutput::velocity)
      .def_readwrite("acceleration", &FlatOutput::acceleration)
      .def_readwrite("jerk", &FlatOutput::jerk)
      .def_readwrite("snap", &FlatOutput::snap)
      .def_readwrite("yaw", &FlatOutput::yaw)
      .def_readwrite("yaw_rate", &FlatOutput::yaw_rate)
      .def_readwrite("yaw_acceleration", &FlatOutput::yaw_acceleration);

  py::class_<FlatState>(m, "FlatState", "State and inputs from differential flatness.")
      .def(py::init<>())
      .def_readonly("status", &FlatState::status)
      .def_readonly("thrust", &FlatState::thrust, "mass-normalised, m/s²")
      .def_readonly("thrust_newton", &FlatState::thrust_newton, "N")
      .def_readonly("thrust_rate", &FlatState::thrust_rate, "m/s³")
      .def_readonly("rotation", &FlatState::rotation, "body to world")
      .def_property_readonly(
          "quaternion",
          [](const FlatState& s) {
            return Eigen::Vector4d(s.quaternion.w(), s.quaternion.x(), s.quaternion.y(),
                                   s.quaternion.z());
          },
          "(w, x, y, z)")
      .def_readonly("body_rates", &FlatState::body_rates, "(p, q, r), rad/s")
      .def_readonly("angular_acceleration", &FlatState::angular_acceleration, "rad/s²")
      .def_readonly("torque", &FlatState::torque, "N m, body frame");

  py::class_<FlatnessSettings>(m, "FlatnessSettings")
      .def(py::init<>())
      .def_readwrite("min_thrust", &FlatnessSettings::min_thrust)
      .def_readwrite("min_heading", &FlatnessSettings::min_heading);

  m.def(
      "flat_state",
      [](const FlatOutput& f, const Vehicle& v, const FlatnessSettings& s) {
        FlatState out;
        flat_state(f, v, out, s);
        return out;
      },
      py::arg("output"), py::arg("vehicle"), py::arg("settings") = FlatnessSettings{},
      "Mellinger & Kumar's flatness map with the exact yaw rate; check .status (Singular).");
  m.def("simplified_yaw_rate", &simplified_yaw_rate, py::arg("output"), py::arg("vehicle"),
        "Mellinger & Kumar's approximate yaw rate psi_dot (z_W . z_B).");
}

/// Piecewise polynomials and waypoint solves.
// The solver, or InvalidArgument before a successful solve() (its trajectory and energy would be
// NaN or zeros that look like a result).
const WaypointSolver& solved(const WaypointSolver& w, const char* what) {
  if (!w.solved()) {
    throw InvalidArgument(std::string("WaypointSolver.") + what,
                          "no solved trajectory: call solve() first (or it failed)");
  }
  return w;
}

void bind_waypoint_solves(py::module_& m) {
  bind_pp<3>(m, "PiecewisePolynomial", "3-D piecewise polynomial in monomial form per segment.");
  bind_pp<1>(m, "PiecewisePolynomial1", "1-D piecewise polynomial (yaw).");

  py::class_<WaypointSolver>(m, "WaypointSolver",
                             "MINCO banded solver of min integral |p^(s)|^2 through waypoints.")
      .def(py::init<int, int, std::vector<bool>, std::vector<bool>>(), py::arg("order"),
           py::arg("num_segments"), py::arg("head_free") = std::vector<bool>{},
           py::arg("tail_free") = std::vector<bool>{})
      .def_property_readonly("order", &WaypointSolver::order)
      .def_property_readonly("num_segments", &WaypointSolver::num_segments)
      .def(
          "solve",
          [](WaypointSolver& w, const Matrix& waypoints, const Vector& durations,
             std::optional<Matrix> head, std::optional<Matrix> tail) {
            const Eigen::Matrix3Xd q = columns_from_rows(waypoints, "waypoints");
            const int n = w.order() - 1;
            const Eigen::Matrix3Xd h = head ? Eigen::Matrix3Xd(head->transpose())
                                            : Eigen::Matrix3Xd(Eigen::Matrix3Xd::Zero(3, n));
            const Eigen::Matrix3Xd t = tail ? Eigen::Matrix3Xd(tail->transpose())
                                            : Eigen::Matrix3Xd(Eigen::Matrix3Xd::Zero(3, n));
            return w.solve(q, durations, h, t);
          },
          py::arg("waypoints"), py::arg("durations"), py::arg("head") = py::none(),
          py::arg("tail") = py::none(),
          "waypoints K x 3, durations K-1; head/tail: (s-1) x 3, row d-1 = derivative d. "
          "Returns a Status.")
      .def_property_readonly("trajectory",
                             [](const WaypointSolver& w) {
                               return PiecewisePolynomial(solved(w, "trajectory").trajectory());
                             })
      .def(
          "energy", [](const WaypointSolver& w) { return solved(w, "energy").energy(); },
          "The energy of the solved trajectory; raises before a successful solve().")
      .def_property_readonly("solved", &WaypointSolver::solved,
                             "True after a successful solve (trajectory and energy raise before).")
      .def(
          "gradient",
          [](WaypointSolver& w) {
            Vector gT(w.num_segments());
            Eigen::Matrix3Xd gq(3, w.num_segments() + 1);
            raise_on(w.gradient(gT, gq), "WaypointSolver.gradient");
            return py::make_tuple(gT, Matrix(gq.transpose()));
          },
          "(dJ/dT (M), dJ/dwaypoints (K x 3)) by MINCO's adjoint.");

  m.def(
      "minimum_derivative_trajectory",
      [](const Matrix& waypoints, const Vector& durations, int order, std::optional<Matrix> head,
         std::optional<Matrix> tail, std::vector<bool> head_free, std::vector<bool> tail_free) {
        const Index n = order >= 1 ? order - 1 : 0;
        const Matrix h = head ? Matrix(head->transpose()) : Matrix(Matrix::Zero(3, n));
        const Matrix t = tail ? Matrix(tail->transpose()) : Matrix(Matrix::Zero(3, n));
        return minimum_derivative_trajectory(waypoints, durations, order, h, t, head_free,
                                             tail_free);
      },
      py::arg("waypoints"), py::arg("durations"), py::arg("order") = 4,
      py::arg("head") = py::none(), py::arg("tail") = py::none(),
      py::arg("head_free") = std::vector<bool>{}, py::arg("tail_free") = std::vector<bool>{},
      "Minimum-derivative trajectory through K x 3 waypoints (raises on bad input).");
  m.def("minimum_derivative_trajectory_1d", &minimum_derivative_trajectory_1d, py::arg("waypoints"),
        py::arg("durations"), py::arg("order") = 4);
}

/// Time allocation (energy + rho * total time over the durations).
void bind_time_allocation(py::module_& m) {
  m.def("time_from_tau", &time_from_tau, py::arg("tau"));
  m.def("tau_from_time", &tau_from_time, py::arg("T"));
  py::class_<TimeAllocationSettings>(m, "TimeAllocationSettings")
      .def(py::init<>())
      .def_readwrite("time_weight", &TimeAllocationSettings::time_weight, "rho")
      .def_readwrite("max_iterations", &TimeAllocationSettings::max_iterations)
      .def_readwrite("gradient_tolerance", &TimeAllocationSettings::gradient_tolerance)
      .def_readwrite("memory", &TimeAllocationSettings::memory)
      .def_readwrite("max_line_search", &TimeAllocationSettings::max_line_search)
      .def_readwrite("armijo", &TimeAllocationSettings::armijo);
  py::class_<TimeAllocationResult>(m, "TimeAllocationResult")
      .def_readonly("status", &TimeAllocationResult::status)
      .def_readonly("iterations", &TimeAllocationResult::iterations)
      .def_readonly("evaluations", &TimeAllocationResult::evaluations)
      .def_readonly("initial_objective", &TimeAllocationResult::initial_objective)
      .def_readonly("objective", &TimeAllocationResult::objective)
      .def_readonly("energy", &TimeAllocationResult::energy)
      .def_readonly("total_time", &TimeAllocationResult::total_time)
      .def_readonly("gradient_norm", &TimeAllocationResult::gradient_norm)
      .def_readonly("solve_time_us", &TimeAllocationResult::solve_time_us);
  py::class_<TimeAllocator>(m, "TimeAllocator",
                            "Minimises energy + rho * total time over the durations (L-BFGS).")
      .def(py::init<int, int, const TimeAllocationSettings&>(), py::arg("order"),
           py::arg("num_segments"), py::arg("settings") = TimeAllocationSettings{})
      .def(
          "optimize",
          [](TimeAllocator& a, const Matrix& waypoints, const Vector& initial) {
            const Eigen::Matrix3Xd q = columns_from_rows(waypoints, "waypoints");
            py::gil_scoped_release release;
            return a.optimize(q, initial);
          },
          py::arg("waypoints"), py::arg("initial_durations"))
      .def(
          "objective",
          [](TimeAllocator& a, const Matrix& waypoints, const Vector& durations) {
            const Eigen::Matrix3Xd q = columns_from_rows(waypoints, "waypoints");
            double K = 0.0;
            Vector g(durations.size());
            raise_on(a.objective(q, durations, K, g), "TimeAllocator.objective");
            return py::make_tuple(K, g);
          },
          py::arg("waypoints"), py::arg("durations"), "(K, dK/dT) at rest ends.")
      .def_property_readonly("durations", [](const TimeAllocator& a) { return a.durations(); })
      .def_property_readonly(
          "trajectory", [](const TimeAllocator& a) { return PiecewisePolynomial(a.trajectory()); });
}

/// Flat trajectories, limit checks and time scaling.
void bind_flat_trajectory(py::module_& m) {
  py::class_<LimitReport>(m, "LimitReport")
      .def_readonly("status", &LimitReport::status)
      .def_readonly("feasible", &LimitReport::feasible)
      .def_readonly("min_thrust", &LimitReport::min_thrust)
      .def_readonly("max_thrust", &LimitReport::max_thrust)
      .def_readonly("max_tilt_rate", &LimitReport::max_tilt_rate)
      .def_readonly("max_yaw_rate", &LimitReport::max_yaw_rate)
      .def_readonly("max_speed", &LimitReport::max_speed)
      .def_readonly("worst_time", &LimitReport::worst_time)
      .def_readonly("samples", &LimitReport::samples);
  py::class_<FlatTrajectory>(m, "FlatTrajectory",
                             "Position polynomial + constant or polynomial yaw.")
      .def(py::init<PiecewisePolynomial, double>(), py::arg("position"), py::arg("yaw") = 0.0)
      .def(py::init<PiecewisePolynomial, PiecewisePolynomial1>(), py::arg("position"),
           py::arg("yaw"))
      .def_property_readonly("position", &FlatTrajectory::position)
      .def_property_readonly("yaw", &FlatTrajectory::yaw)
      .def_property_readonly("total_duration", &FlatTrajectory::total_duration)
      .def(
          "flat_output",
          [](const FlatTrajectory& tr, double t) {
            FlatOutput f;
            tr.flat_output(t, f);
            return f;
          },
          py::arg("t"))
      .def(
          "state",
          [](const FlatTrajectory& tr, double t, const Vehicle& v) {
            FlatState s;
            tr.state(t, v, s);
            return s;
          },
          py::arg("t"), py::arg("vehicle"))
      .def("scale_time", &FlatTrajectory::scale_time, py::arg("k"))
      .def(
          "sample",
          [](const FlatTrajectory& tr, double rate, const Vehicle& v) {
            return sample_dict(tr, rate, v);
          },
          py::arg("rate_hz"), py::arg("vehicle"),
          "Dict of numpy arrays sampled at rate_hz (end included).");
  m.def("heading_yaw", &heading_yaw, py::arg("position"), py::arg("order") = 4,
        py::arg("min_speed") = 1e-3, "Yaw through the velocity heading at the knots.");
  m.def("check_limits", &check_limits, py::arg("trajectory"), py::arg("vehicle"),
        py::arg("samples_per_segment") = 50, py::arg("time_scale") = 1.0);
  py::class_<TimeScalingSettings>(m, "TimeScalingSettings")
      .def(py::init<>())
      .def_readwrite("samples_per_segment", &TimeScalingSettings::samples_per_segment)
      .def_readwrite("tolerance", &TimeScalingSettings::tolerance)
      .def_readwrite("allow_speed_up", &TimeScalingSettings::allow_speed_up)
      .def_readwrite("max_doublings", &TimeScalingSettings::max_doublings);
  py::class_<TimeScalingResult>(m, "TimeScalingResult")
      .def_readonly("status", &TimeScalingResult::status)
      .def_readonly("factor", &TimeScalingResult::factor)
      .def_readonly("report", &TimeScalingResult::report);
  m.def("scale_to_limits", &scale_to_limits, py::arg("trajectory"), py::arg("vehicle"),
        py::arg("settings") = TimeScalingSettings{},
        "Scales the FlatTrajectory in place (T -> kT) to the smallest feasible k.");
}

/// The certified polynomial collision checks.
void bind_collision_checks(py::module_& m) {
  py::class_<CollisionCheckSettings>(m, "CollisionCheckSettings")
      .def(py::init<>())
      .def_readwrite("tolerance", &CollisionCheckSettings::tolerance)
      .def_readwrite("max_depth", &CollisionCheckSettings::max_depth);
  py::class_<CollisionResult>(m, "CollisionResult")
      .def_readonly("status", &CollisionResult::status)
      .def_readonly("free", &CollisionResult::free)
      .def_readonly("violation_found", &CollisionResult::violation_found)
      .def_readonly("time", &CollisionResult::time);
  using HalfSpaceCheck = CollisionResult (*)(const PiecewisePolynomial&, const Vector3&, double,
                                             const CollisionCheckSettings&) noexcept;
  using BoxCheck = CollisionResult (*)(const PiecewisePolynomial&, const Vector3&, const Vector3&,
                                       const CollisionCheckSettings&) noexcept;
  using HalfSpaceTypeCheck = CollisionResult (*)(const PiecewisePolynomial&, const HalfSpace&,
                                                 const CollisionCheckSettings&) noexcept;
  using BoxTypeCheck = CollisionResult (*)(const PiecewisePolynomial&, const Box&,
                                           const CollisionCheckSettings&) noexcept;
  m.def("check_half_space", static_cast<HalfSpaceTypeCheck>(&check_half_space),
        py::arg("trajectory"), py::arg("half_space"),
        py::arg("settings") = CollisionCheckSettings{},
        "Certified check that p(t) stays on the allowed side of a HalfSpace.");
  m.def("check_inside_box", static_cast<BoxTypeCheck>(&check_inside_box), py::arg("trajectory"),
        py::arg("box"), py::arg("settings") = CollisionCheckSettings{});
  m.def("check_outside_box", static_cast<BoxTypeCheck>(&check_outside_box), py::arg("trajectory"),
        py::arg("box"), py::arg("settings") = CollisionCheckSettings{});
  m.def("check_half_space", static_cast<HalfSpaceCheck>(&check_half_space), py::arg("trajectory"),
        py::arg("normal"), py::arg("offset"), py::arg("settings") = CollisionCheckSettings{},
        "Certified check that normal . p(t) <= offset for all t.");
  m.def("check_inside_box", static_cast<BoxCheck>(&check_inside_box), py::arg("trajectory"),
        py::arg("lower"), py::arg("upper"), py::arg("settings") = CollisionCheckSettings{});
  m.def("check_outside_box", static_cast<BoxCheck>(&check_outside_box), py::arg("trajectory"),
        py::arg("lower"), py::arg("upper"), py::arg("settings") = CollisionCheckSettings{});
}

}  // namespace

void bind_multicopter_poly(py::module_& m) {
  // Idempotent: bind_multicopter() calls this once; a second call must not re-register types.
  if (py::hasattr(m, "PiecewisePolynomial")) return;
  bind_flatness(m);
  bind_waypoint_solves(m);
  bind_time_allocation(m);
  bind_flat_trajectory(m);
  bind_collision_checks(m);
}

}  // namespace trackmpc::python
