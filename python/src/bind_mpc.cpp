// Python bindings of the mpc layer: constraints, steady-state parametrisation and target (5),
// the Controller interface and its implementations (the tracking MPC (6), the MPC for tracking
// (8)-(9), the periodic and harmonic MPC for tracking, the target + LQR baseline, the redesigned
// tracking MPC) and the reference r(t).
// numpy in/out; control() returns a copy of the result (of the controller's own result type);
// r may be a p-vector or a p x (1 + preview) window.
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "bindings.hpp"

#include "trackmpc/core.hpp"
#include "trackmpc/mpc.hpp"

namespace trackmpc::python {

namespace {
using namespace trackmpc::mpc;
using trackmpc::estimation::DisturbanceModel;

Vector or_empty(const std::optional<Vector>& v) {
  return v ? *v : Vector();
}

std::vector<Vector> scalars_to_vectors(const std::vector<double>& values) {
  std::vector<Vector> out;
  out.reserve(values.size());
  for (double v : values) out.push_back(Vector::Constant(1, v));
  return out;
}

std::string format_vector(const Vector& v) {
  std::ostringstream s;
  s << "[";
  for (Index i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v(i);
  s << "]";
  return s.str();
}

constexpr const char* kControlDoc =
    "u for the state x, the reference r (a p-vector r(k), or a p x (1 + preview) window with "
    "r(k+j) in column j) and the disturbance estimate d_hat (None: d_hat = 0). Never raises: "
    "wrong sizes or NaN give status InvalidInput and the fallback input. Returns a copy of the "
    "result.";

/// control(x, r, d_hat=None) and result() of a concrete controller, returning its own result
/// type (TrackingMpcResult, MpcForTrackingResult, ...) by value.
template <class Ctl>
void def_controller(py::class_<Ctl, Controller>& c) {
  using Result = std::decay_t<decltype(std::declval<const Ctl&>().result())>;
  c.def(
       "control",
       [](Ctl& ctl, const py::object& x, const Matrix& r, const py::object& d) {
         const Vector xv = vector_argument(x, "x");
         const Vector dv = d.is_none() ? Vector() : vector_argument(d, "d_hat");
         return Result(ctl.control(xv, r, dv));
       },
       py::arg("x"), py::arg("r"), py::arg("d_hat") = py::none(), kControlDoc)
      .def(
          "result", [](const Ctl& ctl) { return Result(ctl.result()); },
          "A copy of the last control() result.");
}

/// Constraints Z and the steady-state parametrisation M_theta.
void bind_constraints(py::module_& m) {
  py::class_<Constraints>(m, "Constraints",
                          "Z = {(x,u): x_min <= x <= x_max, u_min <= u <= u_max, "
                          "H_x x + H_u u <= h} (seed eq. (2)).")
      .def(py::init([](const Vector& x_min, const Vector& x_max, const Vector& u_min,
                       const Vector& u_max, std::optional<Matrix> H_x, std::optional<Matrix> H_u,
                       std::optional<Vector> h, std::optional<Vector> center) {
             Constraints z = Constraints::box(x_min, x_max, u_min, u_max);
             if (H_x) z.H_x = *H_x;
             if (H_u) z.H_u = *H_u;
             if (h) z.h = *h;
             if (center) z.center = *center;
             return z;
           }),
           py::arg("x_min"), py::arg("x_max"), py::arg("u_min"), py::arg("u_max"),
           py::arg("H_x") = py::none(), py::arg("H_u") = py::none(), py::arg("h") = py::none(),
           py::arg("center") = py::none())
      .def_static("symmetric_box", &Constraints::symmetric_box, py::arg("n"), py::arg("x_max"),
                  py::arg("m"), py::arg("u_max"))
      .def_readwrite("x_min", &Constraints::x_min)
      .def_readwrite("x_max", &Constraints::x_max)
      .def_readwrite("u_min", &Constraints::u_min)
      .def_readwrite("u_max", &Constraints::u_max)
      .def_readwrite("H_x", &Constraints::H_x)
      .def_readwrite("H_u", &Constraints::H_u)
      .def_readwrite("h", &Constraints::h)
      .def_readwrite("center", &Constraints::center)
      .def("validate", &Constraints::validate, py::arg("n"), py::arg("m"))
      .def("scaled", &Constraints::scaled, py::arg("lam"))
      .def("contains", &Constraints::contains, py::arg("x"), py::arg("u"), py::arg("tol") = 1e-9);

  py::class_<SteadyStateParametrisation>(m, "SteadyStateParametrisation",
                                         "(x_s, u_s) = M_theta theta (theory.md A.1).")
      .def(py::init<const model::LinearModel&, const DisturbanceModel&, double>(), py::arg("model"),
           py::arg("disturbance") = DisturbanceModel{}, py::arg("tol") = 1e-9)
      .def_property_readonly("M_theta", &SteadyStateParametrisation::M_theta)
      .def_property_readonly("M_x", &SteadyStateParametrisation::M_x)
      .def_property_readonly("M_u", &SteadyStateParametrisation::M_u)
      .def_property_readonly("N_theta", &SteadyStateParametrisation::N_theta)
      .def_property_readonly("G_d", &SteadyStateParametrisation::G_d)
      .def_property_readonly("N_d", &SteadyStateParametrisation::N_d)
      .def_property_readonly("n_theta", &SteadyStateParametrisation::n_theta)
      .def_property_readonly("rank_dynamics", &SteadyStateParametrisation::rank_dynamics)
      .def_property_readonly("steady_state_rank", &SteadyStateParametrisation::steady_state_rank)
      .def_property_readonly("every_output_reachable",
                             &SteadyStateParametrisation::every_output_reachable)
      .def_property_readonly("constrained_outputs",
                             &SteadyStateParametrisation::constrained_outputs)
      .def_property_readonly("reachability_message",
                             &SteadyStateParametrisation::reachability_message);
}

/// The steady-state target optimiser (5): settings, result and solver.
void bind_target(py::module_& m) {
  py::class_<TargetSettings>(m, "TargetSettings")
      .def(py::init<>())
      .def_readwrite("Q_s", &TargetSettings::Q_s)
      .def_readwrite("R_s", &TargetSettings::R_s)
      .def_readwrite("lam", &TargetSettings::lambda)
      .def_readwrite("use_custom_set", &TargetSettings::use_custom_set)
      .def_readwrite("custom_set", &TargetSettings::custom_set)
      .def_readwrite("exact_first", &TargetSettings::exact_first)
      .def_readwrite("tol_reached", &TargetSettings::tol_reached)
      .def_readwrite("regularisation", &TargetSettings::regularisation)
      .def_readwrite("require_every_output_reachable",
                     &TargetSettings::require_every_output_reachable)
      .def_readwrite("qp", &TargetSettings::qp);

  py::class_<TargetResult>(m, "TargetResult")
      .def_readonly("status", &TargetResult::status)
      .def_readonly("admissible", &TargetResult::admissible)
      .def_readonly("x_s", &TargetResult::x_s)
      .def_readonly("u_s", &TargetResult::u_s)
      .def_readonly("y_s", &TargetResult::y_s)
      .def_readonly("theta", &TargetResult::theta)
      .def_readonly("cost", &TargetResult::cost)
      .def_readonly("iterations", &TargetResult::iterations)
      .def_readonly("solve_time_us", &TargetResult::solve_time_us);

  py::class_<SteadyStateTarget>(m, "SteadyStateTarget", "Steady-state target optimiser (5).")
      .def(py::init<const model::LinearModel&, const Constraints&, const TargetSettings&,
                    const DisturbanceModel&>(),
           py::arg("model"), py::arg("constraints"), py::arg("settings") = TargetSettings{},
           py::arg("disturbance") = DisturbanceModel{})
      .def(
          "solve",
          [](SteadyStateTarget& t, const Vector& r, std::optional<Vector> d) {
            return d ? TargetResult(t.solve(r, *d)) : TargetResult(t.solve(r));
          },
          py::arg("r"), py::arg("d_hat") = py::none())
      .def_property_readonly("parametrisation", &SteadyStateTarget::parametrisation,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("steady_state_set", &SteadyStateTarget::steady_state_set)
      .def_property_readonly("reachability_message", &SteadyStateTarget::reachability_message);
}

/// TerminalKind, Fallback and OffsetCost.
void bind_mpc_enums(py::module_& m) {
  py::enum_<TerminalKind>(m, "TerminalKind",
                          "Terminal ingredients of (6d) / (8e), shared by both MPCs.")
      .value("InvariantSet", TerminalKind::InvariantSet)
      .value("Equality", TerminalKind::Equality)
      .value("NoTerminal", TerminalKind::None)
      .def_property_readonly("text", [](TerminalKind k) { return std::string(to_string(k)); });
  py::enum_<QpCoordinates>(m, "QpCoordinates",
                           "The condensed QP's decision variables (docs/mpc.md \"Terminal-state "
                           "coordinates\"); the QP and its solution are the same in both.")
      .value("Auto", QpCoordinates::Auto)
      .value("Inputs", QpCoordinates::Inputs)
      .value("TerminalState", QpCoordinates::TerminalState)
      .def_property_readonly("text", [](QpCoordinates k) { return std::string(to_string(k)); });
  py::enum_<Fallback>(m, "Fallback", "What control() applied when the QP could not be solved.")
      .value("NoFallback", Fallback::None)
      .value("ShiftedPlan", Fallback::ShiftedPlan)
      .value("TerminalLaw", Fallback::TerminalLaw)
      .value("SteadyInput", Fallback::SteadyInput)
      .def_property_readonly("text", [](Fallback f) { return std::string(to_string(f)); });
  py::enum_<OffsetCost>(m, "OffsetCost")
      .value("StateQuadratic", OffsetCost::StateQuadratic)
      .value("OutputQuadratic", OffsetCost::OutputQuadratic)
      .value("StateOneNorm", OffsetCost::StateOneNorm)
      .value("StateInfNorm", OffsetCost::StateInfNorm);
}

/// The results: the core every controller fills, and what each adds.
void bind_mpc_results(py::module_& m) {
  py::class_<ControlResult>(m, "ControlResult",
                            "The result core every Controller fills (a copy in Python).")
      .def_readonly("status", &ControlResult::status, "Optimal, or why not (fallback applied)")
      .def_readonly("fallback", &ControlResult::fallback)
      .def_readonly("u", &ControlResult::u, "the input to apply, size m")
      .def_readonly("x_s", &ControlResult::x_s, "the (artificial) steady state steered to")
      .def_readonly("u_s", &ControlResult::u_s)
      .def_readonly("y_s", &ControlResult::y_s, "its output: the (artificial) reference r^a")
      .def_readonly("x_pred", &ControlResult::x_pred, "n x (N+1) predicted states")
      .def_readonly("u_pred", &ControlResult::u_pred, "m x N predicted inputs")
      .def_readonly("plan_age", &ControlResult::plan_age)
      .def_readonly("cost", &ControlResult::cost, "optimal cost (without 1/2)")
      .def_readonly("qp", &ControlResult::qp, "the last QP solve (a QpInfo)")
      .def_readonly("solve_time_us", &ControlResult::solve_time_us, "whole control() call, µs")
      .def("__repr__", [](const ControlResult& r) {
        return "<ControlResult status=" + std::string(to_string(r.status)) +
               " fallback=" + to_string(r.fallback) + " u=" + format_vector(r.u) +
               " y_s=" + format_vector(r.y_s) + ">";
      });
  py::class_<TrackingMpcResult, ControlResult>(m, "TrackingMpcResult",
                                               "(x_s, u_s, y_s) is the target (x_r, u_r) of (5).")
      .def_readonly("target_admissible", &TrackingMpcResult::target_admissible,
                    "r itself is reachable in Z_s");
  py::class_<MpcForTrackingResult, ControlResult>(
      m, "MpcForTrackingResult",
      "(x_s, u_s) is the artificial steady state, y_s = r_a the artificial reference of (8).")
      .def_readonly("theta", &MpcForTrackingResult::theta)
      .def_readonly("x_t", &MpcForTrackingResult::x_t)
      .def_readonly("offset_cost", &MpcForTrackingResult::offset_cost)
      .def_property_readonly(
          "r_a", [](const MpcForTrackingResult& r) { return r.y_s; },
          "the artificial reference r^a (= y_s)");
  py::class_<TargetLqrResult, ControlResult>(m, "TargetLqrResult")
      .def_readonly("target_admissible", &TargetLqrResult::target_admissible);
}

/// The Controller interface (the base class of every controller below).
void bind_controller(py::module_& m) {
  py::class_<Controller>(m, "Controller",
                         "Abstract base of every controller: control(x, r, d_hat), result(), "
                         "reset(); what sim.ClosedLoop drives.")
      .def_property_readonly("name", [](const Controller& c) { return std::string(c.name()); })
      .def_property_readonly("nx", &Controller::nx, "state size n")
      .def_property_readonly("nu", &Controller::nu, "input size m")
      .def_property_readonly("ny", &Controller::ny, "output (reference) size p")
      .def_property_readonly("nd", &Controller::nd, "disturbance-estimate size (0: none)")
      .def_property_readonly("preview", &Controller::preview, "reference samples read beyond r(k)")
      .def(
          "control",
          [](Controller& c, const py::object& x, const Matrix& r, const py::object& d) {
            const Vector xv = vector_argument(x, "x");
            const Vector dv = d.is_none() ? Vector() : vector_argument(d, "d_hat");
            return ControlResult(c.control(xv, r, dv));
          },
          py::arg("x"), py::arg("r"), py::arg("d_hat") = py::none(), kControlDoc)
      .def(
          "result", [](const Controller& c) { return ControlResult(c.result()); },
          "A copy of the last control() result.")
      .def("reset", &Controller::reset,
           "Forget the stored plan (fallback) and the solver's warm start.")
      .def("__repr__", [](const Controller& c) {
        return "<" + std::string(c.name()) + " nx=" + std::to_string(c.nx()) +
               " nu=" + std::to_string(c.nu()) + " ny=" + std::to_string(c.ny()) + ">";
      });
}

/// The standard tracking MPC (6): settings and controller.
void bind_tracking_mpc(py::module_& m) {
  py::class_<TrackingMpcSettings>(m, "TrackingMpcSettings")
      .def(py::init<>())
      .def_readwrite("horizon", &TrackingMpcSettings::horizon)
      .def_readwrite("Q", &TrackingMpcSettings::Q)
      .def_readwrite("R", &TrackingMpcSettings::R)
      .def_readwrite("K", &TrackingMpcSettings::K)
      .def_readwrite("P", &TrackingMpcSettings::P)
      .def_readwrite("terminal", &TrackingMpcSettings::terminal)
      .def_readwrite("lam", &TrackingMpcSettings::lambda)
      .def_readwrite("target", &TrackingMpcSettings::target)
      .def_readwrite("qp", &TrackingMpcSettings::qp)
      .def_readwrite("backend", &TrackingMpcSettings::backend)
      .def_readwrite("condensing", &TrackingMpcSettings::condensing)
      .def_readwrite("preview", &TrackingMpcSettings::preview,
                     "0 (set-point) or the horizon N: control() reads r(k..k+N), the target is "
                     "computed for r(k+N) and the cost gains the preview terms (docs/mpc.md)")
      .def_readwrite("Q_preview", &TrackingMpcSettings::Q_preview,
                     "p x p PSD weight of ||C x(j) + D u(j) - r(k+j)||^2; required iff preview > 0")
      .def_readwrite("max_set_iterations", &TrackingMpcSettings::max_set_iterations)
      .def_readwrite("tol_state", &TrackingMpcSettings::tol_state);

  py::class_<TrackingMpc, Controller> tracking(m, "TrackingMpc",
                                               "Tracking MPC (6) with terminal set X_f(r).");
  tracking
      .def(py::init([](const model::LinearModel& model, const Constraints& z,
                       const TrackingMpcSettings& s, const DisturbanceModel& d) {
             return interruptible([&] { return std::make_unique<TrackingMpc>(model, z, s, d); });
           }),
           py::arg("model"), py::arg("constraints"), py::arg("settings") = TrackingMpcSettings{},
           py::arg("disturbance") = DisturbanceModel{})
      .def(
          "feasible_set",
          [](const TrackingMpc& c, const Vector& r, Index i, Index j, std::optional<Vector> d) {
            return Matrix(c.feasible_set(r, i, j, or_empty(d)).vertices());
          },
          py::arg("r"), py::arg("i") = 0, py::arg("j") = 1, py::arg("d_hat") = py::none(),
          "Vertices (2 x K, counter-clockwise) of X_N(r) projected onto (x_i, x_j).")
      .def(
          "is_feasible",
          [](const TrackingMpc& c, const Vector& x, const Vector& r, std::optional<Vector> d) {
            return c.is_feasible(x, r, or_empty(d));
          },
          py::arg("x"), py::arg("r"), py::arg("d_hat") = py::none())
      .def(
          "terminal_set_vertices",
          [](const TrackingMpc& c, const Vector& r) {
            return Matrix(c.terminal_set(r).vertices_2d());
          },
          py::arg("r"), "Vertices of X_f(r) (n = 2 only).")
      .def(
          "terminal_set_facets",
          [](const TrackingMpc& c, const Vector& r) { return c.terminal_set(r).num_constraints(); },
          py::arg("r"))
      .def_property_readonly("horizon", &TrackingMpc::horizon)
      .def_property_readonly("condensing", &TrackingMpc::condensing)
      .def_property_readonly("backend", &TrackingMpc::backend)
      .def_property_readonly("K", &TrackingMpc::K)
      .def_property_readonly("P", &TrackingMpc::P)
      .def_property_readonly(
          "settings", [](const TrackingMpc& c) { return c.settings(); },
          "a copy of the settings used")
      .def_property_readonly("target", &TrackingMpc::target,
                             py::return_value_policy::reference_internal,
                             "the target calculator (5) the controller uses");
  def_controller(tracking);
}

/// The MPC for tracking (8)-(9): settings and controller.
void bind_mpc_for_tracking(py::module_& m) {
  py::class_<MpcForTrackingSettings>(m, "MpcForTrackingSettings")
      .def(py::init<>())
      .def_readwrite("horizon", &MpcForTrackingSettings::horizon)
      .def_readwrite("Q", &MpcForTrackingSettings::Q)
      .def_readwrite("R", &MpcForTrackingSettings::R)
      .def_readwrite("K", &MpcForTrackingSettings::K)
      .def_readwrite("P", &MpcForTrackingSettings::P)
      .def_readwrite("terminal", &MpcForTrackingSettings::terminal,
                     "InvariantSet or Equality (NoTerminal is rejected)")
      .def_readwrite("lam", &MpcForTrackingSettings::lambda)
      .def_readwrite("offset", &MpcForTrackingSettings::offset)
      .def_readwrite("T", &MpcForTrackingSettings::T)
      .def_readwrite("Q_s", &MpcForTrackingSettings::Q_s)
      .def_readwrite("R_s", &MpcForTrackingSettings::R_s)
      .def_readwrite("alpha", &MpcForTrackingSettings::alpha)
      .def_readwrite("epigraph_regularisation", &MpcForTrackingSettings::epigraph_regularisation)
      .def_readwrite("theta_regularisation", &MpcForTrackingSettings::theta_regularisation)
      .def_readwrite("target", &MpcForTrackingSettings::target)
      .def_readwrite("qp", &MpcForTrackingSettings::qp)
      .def_readwrite("backend", &MpcForTrackingSettings::backend)
      .def_readwrite("condensing", &MpcForTrackingSettings::condensing)
      .def_readwrite("qp_coordinates", &MpcForTrackingSettings::qp_coordinates)
      .def_readwrite("preview", &MpcForTrackingSettings::preview,
                     "0 (set-point) or the horizon N: control() reads r(k..k+N), V_O and x_t use "
                     "r(k+N) and the cost gains the preview terms (docs/mpc.md)")
      .def_readwrite("Q_preview", &MpcForTrackingSettings::Q_preview,
                     "p x p PSD weight of ||C x(j) + D u(j) - r(k+j)||^2; required iff preview > 0")
      .def_readwrite("max_set_iterations", &MpcForTrackingSettings::max_set_iterations)
      .def_readwrite("tol_state", &MpcForTrackingSettings::tol_state);

  py::class_<MpcForTracking, Controller> mft(m, "MpcForTracking",
                                             "MPC for tracking (8)-(9), Limon et al. 2008.");
  mft.def(py::init([](const model::LinearModel& model, const Constraints& z,
                      const MpcForTrackingSettings& s, const DisturbanceModel& d) {
            return interruptible([&] { return std::make_unique<MpcForTracking>(model, z, s, d); });
          }),
          py::arg("model"), py::arg("constraints"), py::arg("settings") = MpcForTrackingSettings{},
          py::arg("disturbance") = DisturbanceModel{})
      .def(
          "feasible_set",
          [](const MpcForTracking& c, Index i, Index j, std::optional<Vector> d) {
            return Matrix(c.feasible_set(i, j, or_empty(d)).vertices());
          },
          py::arg("i") = 0, py::arg("j") = 1, py::arg("d_hat") = py::none(),
          "Vertices of X_N^t projected onto (x_i, x_j).")
      .def(
          "terminal_projection",
          [](const MpcForTracking& c, Index i, Index j) {
            return Matrix(c.terminal_projection(i, j).vertices());
          },
          py::arg("i") = 0, py::arg("j") = 1, "Vertices of Proj_x Gamma.")
      .def(
          "steady_state_projection",
          [](const MpcForTracking& c, Index i, Index j) {
            return Matrix(c.steady_state_projection(i, j).vertices());
          },
          py::arg("i") = 0, py::arg("j") = 1, "Vertices of Proj_x Z_s.")
      .def(
          "is_feasible",
          [](const MpcForTracking& c, const Vector& x, std::optional<Vector> d) {
            return c.is_feasible(x, or_empty(d));
          },
          py::arg("x"), py::arg("d_hat") = py::none())
      .def_property_readonly("horizon", &MpcForTracking::horizon)
      .def_property_readonly("K", &MpcForTracking::K)
      .def_property_readonly("P", &MpcForTracking::P)
      .def_property_readonly(
          "settings", [](const MpcForTracking& c) { return c.settings(); },
          "a copy of the settings used")
      .def_property_readonly("target", &MpcForTracking::target,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("qp_variables", &MpcForTracking::qp_variables)
      .def_property_readonly("qp_constraints", &MpcForTracking::qp_constraints)
      .def_property_readonly("condensing", &MpcForTracking::condensing)
      .def_property_readonly("backend", &MpcForTracking::backend)
      .def_property_readonly("qp_coordinates", &MpcForTracking::qp_coordinates)
      .def_property_readonly("gamma_iterations",
                             [](const MpcForTracking& c) { return c.invariant_set().iterations; })
      .def_property_readonly("gamma_facets", [](const MpcForTracking& c) {
        return c.invariant_set().gamma.num_constraints();
      });
  def_controller(mft);
}

/// What the periodic and the harmonic MPC share: sizes, settings, the feasible set, control().
template <class C>
void def_periodic_common(py::class_<C, Controller>& cls) {
  cls.def_property_readonly("horizon", &C::horizon)
      .def_property_readonly("period", &C::period)
      .def_property_readonly(
          "settings", [](const C& c) { return c.settings(); },
          "a copy of the settings used (defaults resolved)")
      .def_property_readonly("qp_variables", &C::qp_variables)
      .def_property_readonly("qp_equalities", &C::qp_equalities)
      .def_property_readonly("qp_constraints", &C::qp_constraints)
      .def_property_readonly("regularisation", &C::regularisation)
      .def(
          "feasible_set",
          [](const C& c, Index i, Index j, std::optional<Vector> d) {
            return Matrix(c.feasible_set(i, j, or_empty(d)).vertices());
          },
          py::arg("i") = 0, py::arg("j") = 1, py::arg("d_hat") = py::none(),
          "Vertices of the feasible set (domain of attraction) projected onto (x_i, x_j).");
  def_controller(cls);
}

/// The MPC for tracking periodic references (Limon et al. 2016): settings, result, controller.
void bind_periodic_mpc(py::module_& m) {
  py::class_<PeriodicMpcSettings>(m, "PeriodicMpcSettings")
      .def(py::init<>())
      .def_readwrite("horizon", &PeriodicMpcSettings::horizon)
      .def_readwrite("period", &PeriodicMpcSettings::period, "T, the reference's period (samples)")
      .def_readwrite("Q", &PeriodicMpcSettings::Q)
      .def_readwrite("R", &PeriodicMpcSettings::R)
      .def_readwrite("S", &PeriodicMpcSettings::S, "weight of the offset cost V_p (empty: 100 I)")
      .def_readwrite("K", &PeriodicMpcSettings::K)
      .def_readwrite("lam", &PeriodicMpcSettings::lambda)
      .def_readwrite("shift_warm_start", &PeriodicMpcSettings::shift_warm_start)
      .def_readwrite("eliminate_equalities", &PeriodicMpcSettings::eliminate_equalities)
      .def_readwrite("regularisation", &PeriodicMpcSettings::regularisation)
      .def_readwrite("qp", &PeriodicMpcSettings::qp)
      .def_readwrite("tol_state", &PeriodicMpcSettings::tol_state);
  py::class_<PeriodicMpcResult, ControlResult>(
      m, "PeriodicMpcResult",
      "(x_s, u_s, y_s) = (x_r(0), u_r(0), y_r(0)), the artificial trajectory at this sample.")
      .def_readonly("x_r", &PeriodicMpcResult::x_r, "n x T artificial trajectory")
      .def_readonly("u_r", &PeriodicMpcResult::u_r, "m x T")
      .def_readonly("y_r", &PeriodicMpcResult::y_r, "p x T, column j pairs r(k+j)")
      .def_readonly("offset_cost", &PeriodicMpcResult::offset_cost, "V_p at the optimum");
  py::class_<PeriodicMpcForTracking, Controller> pmpc(
      m, "PeriodicMpcForTracking",
      "MPC for tracking periodic references (Limon et al. 2016); r is a p x T window.");
  pmpc.def(py::init([](const model::LinearModel& model, const Constraints& z,
                       const PeriodicMpcSettings& s, const DisturbanceModel& d) {
             return interruptible(
                 [&] { return std::make_unique<PeriodicMpcForTracking>(model, z, s, d); });
           }),
           py::arg("model"), py::arg("constraints"), py::arg("settings"),
           py::arg("disturbance") = DisturbanceModel{});
  def_periodic_common(pmpc);
}

/// The harmonic MPC (Krupa et al.): settings, result and controller.
void bind_harmonic_mpc(py::module_& m) {
  py::class_<HarmonicMpcSettings>(m, "HarmonicMpcSettings")
      .def(py::init<>())
      .def_readwrite("horizon", &HarmonicMpcSettings::horizon)
      .def_readwrite("period", &HarmonicMpcSettings::period, "T >= 3: omega = 2 pi / T")
      .def_readwrite("Q", &HarmonicMpcSettings::Q)
      .def_readwrite("R", &HarmonicMpcSettings::R)
      .def_readwrite("S", &HarmonicMpcSettings::S, "weight of V_h (empty: 100 I)")
      .def_readwrite("K", &HarmonicMpcSettings::K)
      .def_readwrite("lam", &HarmonicMpcSettings::lambda)
      .def_readwrite("facets", &HarmonicMpcSettings::facets,
                     "M, facets of each cone's inner polygon (a multiple of T; 0: >= 16)")
      .def_readwrite("shift_warm_start", &HarmonicMpcSettings::shift_warm_start)
      .def_readwrite("eliminate_equalities", &HarmonicMpcSettings::eliminate_equalities)
      .def_readwrite("regularisation", &HarmonicMpcSettings::regularisation)
      .def_readwrite("qp", &HarmonicMpcSettings::qp)
      .def_readwrite("tol_state", &HarmonicMpcSettings::tol_state);
  py::class_<HarmonicMpcResult, ControlResult>(
      m, "HarmonicMpcResult",
      "x_h(j) = x_e + x_sin sin(omega j) + x_cos cos(omega j), u_h alike; y_h is p x T.")
      .def_readonly("x_e", &HarmonicMpcResult::x_e)
      .def_readonly("x_sin", &HarmonicMpcResult::x_sin)
      .def_readonly("x_cos", &HarmonicMpcResult::x_cos)
      .def_readonly("u_e", &HarmonicMpcResult::u_e)
      .def_readonly("u_sin", &HarmonicMpcResult::u_sin)
      .def_readonly("u_cos", &HarmonicMpcResult::u_cos)
      .def_readonly("y_h", &HarmonicMpcResult::y_h)
      .def_readonly("offset_cost", &HarmonicMpcResult::offset_cost, "V_h at the optimum");
  py::class_<HarmonicMpcForTracking, Controller> hmpc(
      m, "HarmonicMpcForTracking",
      "Harmonic MPC for tracking (Krupa et al.): a single-harmonic artificial reference.");
  hmpc.def(py::init([](const model::LinearModel& model, const Constraints& z,
                       const HarmonicMpcSettings& s, const DisturbanceModel& d) {
             return interruptible(
                 [&] { return std::make_unique<HarmonicMpcForTracking>(model, z, s, d); });
           }),
           py::arg("model"), py::arg("constraints"), py::arg("settings"),
           py::arg("disturbance") = DisturbanceModel{})
      .def_property_readonly("facets", &HarmonicMpcForTracking::facets);
  def_periodic_common(hmpc);
}

/// Target + LQR (the two-layer baseline): settings and controller.
void bind_target_lqr(py::module_& m) {
  py::class_<TargetLqrSettings>(m, "TargetLqrSettings")
      .def(py::init<>())
      .def_readwrite("Q", &TargetLqrSettings::Q)
      .def_readwrite("R", &TargetLqrSettings::R)
      .def_readwrite("K", &TargetLqrSettings::K)
      .def_readwrite("lam", &TargetLqrSettings::lambda)
      .def_readwrite("target", &TargetLqrSettings::target);

  py::class_<TargetLqr, Controller> tlqr(
      m, "TargetLqr",
      "The target (5) for r and the LQR law around it, u = u_s + K(x - x_s), clipped to the "
      "input box (no state constraint enforced: a baseline).");
  tlqr.def(py::init<const model::LinearModel&, const Constraints&, const TargetLqrSettings&,
                    const DisturbanceModel&>(),
           py::arg("model"), py::arg("constraints"), py::arg("settings") = TargetLqrSettings{},
           py::arg("disturbance") = DisturbanceModel{})
      .def_property_readonly("K", &TargetLqr::K)
      .def_property_readonly("P", &TargetLqr::P, "the Riccati solution of the LQR for (Q, R)")
      .def_property_readonly(
          "settings", [](const TargetLqr& c) { return c.settings(); },
          "a copy of the settings used")
      .def_property_readonly("target", &TargetLqr::target,
                             py::return_value_policy::reference_internal);
  def_controller(tlqr);
}

/// The redesign remedy: one TrackingMpc per known setpoint.
void bind_redesigned_tracking_mpc(py::module_& m) {
  py::class_<RedesignedTrackingMpc, Controller> redesign(
      m, "RedesignedTrackingMpc",
      "One TrackingMpc per setpoint known a priori, each with its own horizon and X_f(r_i); "
      "control() uses the controller of the setpoint nearest to r(k).");
  redesign
      .def(py::init<const model::LinearModel&, const Constraints&, std::vector<Vector>,
                    const std::vector<Index>&, const TrackingMpcSettings&>(),
           py::arg("model"), py::arg("constraints"), py::arg("setpoints"), py::arg("horizons"),
           py::arg("settings") = TrackingMpcSettings{})
      .def(py::init([](const model::LinearModel& mdl, const Constraints& z,
                       const std::vector<double>& setpoints, const std::vector<Index>& horizons,
                       const TrackingMpcSettings& s) {
             return new RedesignedTrackingMpc(mdl, z, scalars_to_vectors(setpoints), horizons, s);
           }),
           py::arg("model"), py::arg("constraints"), py::arg("setpoints"), py::arg("horizons"),
           py::arg("settings") = TrackingMpcSettings{}, "Scalar setpoints (p = 1).")
      .def(
          "select", [](const RedesignedTrackingMpc& c, const Vector& r) { return c.select(r); },
          py::arg("r"), "The index of the controller control() would use for r.")
      .def("controller", &RedesignedTrackingMpc::controller, py::arg("i"),
           py::return_value_policy::reference_internal)
      .def_property_readonly("setpoints", &RedesignedTrackingMpc::setpoints);
  def_controller(redesign);
}

/// The reference r(t) and its Kind.
void bind_reference(py::module_& m) {
  py::class_<Reference> ref(m, "Reference",
                            "The reference r(t) a controller tracks: constant, piecewise (zero-"
                            "order hold), ramp, sine or sampled (linear interpolation). Times in "
                            "s; with sample time 1, t is the sample index.");
  py::enum_<Reference::Kind>(ref, "Kind")
      .value("Constant", Reference::Kind::Constant)
      .value("Piecewise", Reference::Kind::Piecewise)
      .value("Ramp", Reference::Kind::Ramp)
      .value("Sine", Reference::Kind::Sine)
      .value("Sampled", Reference::Kind::Sampled);
  ref.def(py::init<>(), "An empty (size 0) reference.")
      .def_static("constant", &Reference::constant, py::arg("value"))
      .def_static(
          "constant", [](double v) { return Reference::constant(Vector::Constant(1, v)); },
          py::arg("value"), "A scalar reference (p = 1).")
      .def_static("piecewise", &Reference::piecewise, py::arg("times"), py::arg("values"),
                  "r(t) = values[i] for times[i] <= t < times[i+1] (values[0] before times[0]).")
      .def_static(
          "piecewise",
          [](std::vector<double> times, const std::vector<double>& values) {
            return Reference::piecewise(std::move(times), scalars_to_vectors(values));
          },
          py::arg("times"), py::arg("values"), "Scalar values (p = 1).")
      .def_static("ramp", &Reference::ramp, py::arg("initial"), py::arg("slope"),
                  py::arg("start") = 0.0, "r(t) = initial + slope * max(0, t - start)")
      .def_static("sine", &Reference::sine, py::arg("offset"), py::arg("amplitude"),
                  py::arg("period"), py::arg("phase") = 0.0,
                  "r(t) = offset + amplitude * sin(2 pi t / period + phase)")
      .def_static("sampled", &Reference::sampled, py::arg("samples"), py::arg("dt"),
                  py::arg("t0") = 0.0, py::arg("periodic") = false,
                  "samples p x K (sample j at t0 + j dt), linear interpolation, the last sample "
                  "held (or repeated with period K dt when periodic).")
      .def(
          "value",
          [](const Reference& r, double t) {
            Vector v = Vector::Zero(r.size());
            r.value(t, v);
            return v;
          },
          py::arg("t"), "r(t), size p.")
      .def(
          "window",
          [](const Reference& r, double t, double dt, Index cols) {
            if (cols < 1) throw InvalidArgument("cols", "expected >= 1 columns");
            Matrix w = Matrix::Zero(r.size(), cols);
            r.window(t, dt, w);
            return w;
          },
          py::arg("t"), py::arg("dt"), py::arg("cols"),
          "p x cols: the columns r(t + j dt), j = 0..cols-1.")
      .def("segment", &Reference::segment, py::arg("t"))
      .def("distinct_values", &Reference::distinct_values)
      .def_property_readonly("kind", &Reference::kind)
      .def_property_readonly("size", &Reference::size, "p, the number of outputs")
      .def_property_readonly("times", &Reference::times)
      .def_property_readonly("values", &Reference::values)
      .def_property_readonly("initial", &Reference::initial)
      .def_property_readonly("slope", &Reference::slope)
      .def_property_readonly("offset", &Reference::offset)
      .def_property_readonly("amplitude", &Reference::amplitude)
      .def_property_readonly("start", &Reference::start)
      .def_property_readonly("period", &Reference::period)
      .def_property_readonly("phase", &Reference::phase)
      .def_property_readonly("samples", &Reference::samples)
      .def_property_readonly("sample_time", &Reference::sample_time)
      .def_property_readonly("periodic", &Reference::periodic)
      .def("__repr__", [](const Reference& r) {
        return "<Reference " + std::string(to_string(r.kind())) + " p=" + std::to_string(r.size()) +
               ">";
      });
}

/// Explicit MPC for tracking: its settings, result and controller (built from the same model,
/// constraints and settings as an MpcForTracking, which it keeps as the QP fallback).
void bind_explicit_mpc(py::module_& m) {
  py::class_<qp::ExplicitQpSettings>(m, "ExplicitQpSettings")
      .def(py::init<>())
      .def_readwrite("max_regions", &qp::ExplicitQpSettings::max_regions)
      .def_readwrite("active_tol", &qp::ExplicitQpSettings::active_tol)
      .def_readwrite("step", &qp::ExplicitQpSettings::step)
      .def_readwrite("min_radius", &qp::ExplicitQpSettings::min_radius)
      .def_readwrite("tol", &qp::ExplicitQpSettings::tol);
  py::class_<ExplicitMpcSettings>(m, "ExplicitMpcSettings")
      .def(py::init<>())
      .def_readwrite("x_min", &ExplicitMpcSettings::x_min, "states explored (empty: Z's box)")
      .def_readwrite("x_max", &ExplicitMpcSettings::x_max)
      .def_readwrite("r_min", &ExplicitMpcSettings::r_min, "references explored (required)")
      .def_readwrite("r_max", &ExplicitMpcSettings::r_max)
      .def_readwrite("explicit_qp", &ExplicitMpcSettings::explicit_qp);
  py::class_<ExplicitMpcResult, ControlResult>(
      m, "ExplicitMpcResult", "region: the critical region used (-1 when the QP answered).")
      .def_readonly("region", &ExplicitMpcResult::region)
      .def_readonly("from_qp", &ExplicitMpcResult::from_qp);
  py::class_<ExplicitMpcForTracking, Controller> ex(
      m, "ExplicitMpcForTracking",
      "MPC for tracking (OutputQuadratic offset) solved explicitly over (x, r); the online QP "
      "answers outside the explored regions.");
  ex.def(py::init([](const model::LinearModel& model, const Constraints& constraints,
                     const MpcForTrackingSettings& settings, const ExplicitMpcSettings& es) {
           return std::make_unique<ExplicitMpcForTracking>(
               MpcForTracking(model, constraints, settings), es);
         }),
         py::arg("model"), py::arg("constraints"), py::arg("settings"),
         py::arg("explicit_settings"))
      .def_property_readonly(
          "regions",
          [](const ExplicitMpcForTracking& c) { return c.explicit_qp().stats().regions; })
      .def_property_readonly("memory_bytes", [](const ExplicitMpcForTracking& c) {
        return c.explicit_qp().stats().memory_bytes;
      });
  def_controller(ex);
}

}  // namespace

void bind_mpc(py::module_& m) {
  bind_constraints(m);
  bind_target(m);
  bind_mpc_enums(m);
  bind_mpc_results(m);
  bind_controller(m);
  bind_tracking_mpc(m);
  bind_mpc_for_tracking(m);
  bind_periodic_mpc(m);
  bind_harmonic_mpc(m);
  bind_explicit_mpc(m);
  bind_target_lqr(m);
  bind_redesigned_tracking_mpc(m);
  bind_reference(m);
}

}  // namespace trackmpc::python
