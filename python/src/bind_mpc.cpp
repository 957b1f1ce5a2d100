// Python bindings of the mpc layer: constraints, steady-state parametrisation and target (5),
// the tracking MPC (6), the MPC for tracking (8)-(9), reference schedules and closed loops.
// numpy in/out; control() returns a copy of the result; closed-loop runs release the GIL.
#include <optional>
#include "bindings.hpp"

#include "trackmpc/mpc.hpp"

namespace trackmpc::python {

namespace {
using namespace trackmpc::mpc;
using trackmpc::estimation::DisturbanceModel;

Vector or_empty(const std::optional<Vector>& v) {
  return v ? *v : Vector();
}
}  // namespace

void bind_mpc(py::module_& m) {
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
                     &TargetSettings::require_every_output_reachable);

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

  py::enum_<TerminalKind>(m, "TerminalKind")
      .value("InvariantSet", TerminalKind::InvariantSet)
      .value("Equality", TerminalKind::Equality)
      .value("NoTerminal", TerminalKind::None);
  py::enum_<Fallback>(m, "Fallback")
      .value("NoFallback", Fallback::None)
      .value("ShiftedPlan", Fallback::ShiftedPlan)
      .value("TerminalLaw", Fallback::TerminalLaw)
      .value("SteadyInput", Fallback::SteadyInput);
  py::enum_<OffsetCost>(m, "OffsetCost")
      .value("StateQuadratic", OffsetCost::StateQuadratic)
      .value("OutputQuadratic", OffsetCost::OutputQuadratic)
      .value("StateOneNorm", OffsetCost::StateOneNorm)
      .value("StateInfNorm", OffsetCost::StateInfNorm);
  py::enum_<TrackingTerminal>(m, "TrackingTerminal")
      .value("InvariantSet", TrackingTerminal::InvariantSet)
      .value("Equality", TrackingTerminal::Equality);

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
      .def_readwrite("backend", &TrackingMpcSettings::backend);

  py::class_<TrackingMpcResult>(m, "TrackingMpcResult")
      .def_readonly("status", &TrackingMpcResult::status)
      .def_readonly("fallback", &TrackingMpcResult::fallback)
      .def_readonly("u", &TrackingMpcResult::u)
      .def_readonly("x_r", &TrackingMpcResult::x_r)
      .def_readonly("u_r", &TrackingMpcResult::u_r)
      .def_readonly("target_admissible", &TrackingMpcResult::target_admissible)
      .def_readonly("x_pred", &TrackingMpcResult::x_pred)
      .def_readonly("u_pred", &TrackingMpcResult::u_pred)
      .def_readonly("plan_age", &TrackingMpcResult::plan_age)
      .def_readonly("cost", &TrackingMpcResult::cost)
      .def_readonly("solve_time_us", &TrackingMpcResult::solve_time_us)
      .def_readonly("qp_iterations", &TrackingMpcResult::qp_iterations);

  py::class_<TrackingMpc>(m, "TrackingMpc", "Tracking MPC (6) with terminal set X_f(r).")
      .def(py::init<const model::LinearModel&, const Constraints&, const TrackingMpcSettings&,
                    const DisturbanceModel&>(),
           py::arg("model"), py::arg("constraints"), py::arg("settings") = TrackingMpcSettings{},
           py::arg("disturbance") = DisturbanceModel{})
      .def(
          "control",
          [](TrackingMpc& c, const Vector& x, const Vector& r, std::optional<Vector> d) {
            return d ? TrackingMpcResult(c.control(x, r, *d)) : TrackingMpcResult(c.control(x, r));
          },
          py::arg("x"), py::arg("r"), py::arg("d_hat") = py::none())
      .def("reset", &TrackingMpc::reset)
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
      .def_property_readonly("K", &TrackingMpc::K)
      .def_property_readonly("P", &TrackingMpc::P);

  py::class_<MpcForTrackingSettings>(m, "MpcForTrackingSettings")
      .def(py::init<>())
      .def_readwrite("horizon", &MpcForTrackingSettings::horizon)
      .def_readwrite("Q", &MpcForTrackingSettings::Q)
      .def_readwrite("R", &MpcForTrackingSettings::R)
      .def_readwrite("K", &MpcForTrackingSettings::K)
      .def_readwrite("P", &MpcForTrackingSettings::P)
      .def_readwrite("terminal", &MpcForTrackingSettings::terminal)
      .def_readwrite("lam", &MpcForTrackingSettings::lambda)
      .def_readwrite("offset", &MpcForTrackingSettings::offset)
      .def_readwrite("T", &MpcForTrackingSettings::T)
      .def_readwrite("Q_s", &MpcForTrackingSettings::Q_s)
      .def_readwrite("R_s", &MpcForTrackingSettings::R_s)
      .def_readwrite("alpha", &MpcForTrackingSettings::alpha)
      .def_readwrite("target", &MpcForTrackingSettings::target)
      .def_readwrite("qp", &MpcForTrackingSettings::qp)
      .def_readwrite("backend", &MpcForTrackingSettings::backend);

  py::class_<MpcForTrackingResult>(m, "MpcForTrackingResult")
      .def_readonly("status", &MpcForTrackingResult::status)
      .def_readonly("fallback", &MpcForTrackingResult::fallback)
      .def_readonly("u", &MpcForTrackingResult::u)
      .def_readonly("r_a", &MpcForTrackingResult::r_a)
      .def_readonly("x_s", &MpcForTrackingResult::x_s)
      .def_readonly("u_s", &MpcForTrackingResult::u_s)
      .def_readonly("theta", &MpcForTrackingResult::theta)
      .def_readonly("x_t", &MpcForTrackingResult::x_t)
      .def_readonly("x_pred", &MpcForTrackingResult::x_pred)
      .def_readonly("u_pred", &MpcForTrackingResult::u_pred)
      .def_readonly("plan_age", &MpcForTrackingResult::plan_age)
      .def_readonly("cost", &MpcForTrackingResult::cost)
      .def_readonly("offset_cost", &MpcForTrackingResult::offset_cost)
      .def_readonly("solve_time_us", &MpcForTrackingResult::solve_time_us)
      .def_readonly("qp_iterations", &MpcForTrackingResult::qp_iterations);

  py::class_<MpcForTracking>(m, "MpcForTracking", "MPC for tracking (8)-(9), Limon et al. 2008.")
      .def(py::init<const model::LinearModel&, const Constraints&, const MpcForTrackingSettings&,
                    const DisturbanceModel&>(),
           py::arg("model"), py::arg("constraints"), py::arg("settings") = MpcForTrackingSettings{},
           py::arg("disturbance") = DisturbanceModel{})
      .def(
          "control",
          [](MpcForTracking& c, const Vector& x, const Vector& r, std::optional<Vector> d) {
            return d ? MpcForTrackingResult(c.control(x, r, *d))
                     : MpcForTrackingResult(c.control(x, r));
          },
          py::arg("x"), py::arg("r"), py::arg("d_hat") = py::none())
      .def("reset", &MpcForTracking::reset)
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
      .def_property_readonly("gamma_iterations",
                             [](const MpcForTracking& c) { return c.invariant_set().iterations; })
      .def_property_readonly("gamma_facets", [](const MpcForTracking& c) {
        return c.invariant_set().gamma.num_constraints();
      });

  py::class_<ReferenceSchedule>(m, "ReferenceSchedule", "Piecewise-constant r(k).")
      .def(py::init<std::vector<Index>, std::vector<Vector>>(), py::arg("starts"),
           py::arg("values"))
      .def(py::init<const Vector&>(), py::arg("value"))
      .def("at", &ReferenceSchedule::at, py::arg("k"))
      .def_property_readonly("starts", &ReferenceSchedule::starts)
      .def_property_readonly("values", &ReferenceSchedule::values);

  py::class_<ClosedLoopTrace>(m, "ClosedLoopTrace")
      .def_readonly("x", &ClosedLoopTrace::x)
      .def_readonly("u", &ClosedLoopTrace::u)
      .def_readonly("r", &ClosedLoopTrace::r)
      .def_readonly("y", &ClosedLoopTrace::y)
      .def_readonly("r_a", &ClosedLoopTrace::r_a)
      .def_readonly("x_s", &ClosedLoopTrace::x_s)
      .def_readonly("cost", &ClosedLoopTrace::cost)
      .def_readonly("solve_time_us", &ClosedLoopTrace::solve_time_us)
      .def_readonly("status", &ClosedLoopTrace::status)
      .def_readonly("fallback", &ClosedLoopTrace::fallback)
      .def_readonly("failures", &ClosedLoopTrace::failures);

  m.def(
      "simulate",
      [](TrackingMpc& c, const model::LinearModel& plant, const Vector& x0,
         const ReferenceSchedule& ref, Index steps) { return simulate(c, plant, x0, ref, steps); },
      py::arg("controller"), py::arg("plant"), py::arg("x0"), py::arg("reference"),
      py::arg("steps"), py::call_guard<py::gil_scoped_release>(),
      "Nominal closed loop of a TrackingMpc (releases the GIL).");
  m.def(
      "simulate",
      [](MpcForTracking& c, const model::LinearModel& plant, const Vector& x0,
         const ReferenceSchedule& ref, Index steps) { return simulate(c, plant, x0, ref, steps); },
      py::arg("controller"), py::arg("plant"), py::arg("x0"), py::arg("reference"),
      py::arg("steps"), py::call_guard<py::gil_scoped_release>(),
      "Nominal closed loop of an MpcForTracking (releases the GIL).");
}

}  // namespace trackmpc::python
