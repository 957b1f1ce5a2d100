// Python bindings of the qp layer: problem types, condensing and the dense active-set solver.
// Matrices and vectors of DenseQp and the solutions are exposed as numpy views of the C++
// storage (writes go through); the stage lists of OcpQp are lists of arrays (assign whole lists).
#include <string>

#include "bindings.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/qp.hpp"

namespace trackmpc::python {

namespace {

/// QP_INF and the problem types: StageDims, OcpQp, DenseQp.
void bind_qp_problems(py::module_& m) {
  using namespace trackmpc::qp;

  m.attr("QP_INF") = kInf;

  py::class_<StageDims>(m, "StageDims", "Sizes of one OcpQp stage.")
      .def(py::init([](Index nx, Index nu, Index ng) {
             return StageDims{nx, nu, ng};
           }),
           py::arg("nx"), py::arg("nu") = 0, py::arg("ng") = 0)
      .def_readwrite("nx", &StageDims::nx)
      .def_readwrite("nu", &StageDims::nu)
      .def_readwrite("ng", &StageDims::ng);

  py::class_<OcpQp>(m, "OcpQp", "Stage-structured QP of horizon N (see docs/qp.md).")
      .def(py::init<const std::vector<StageDims>&>(), py::arg("dims"))
      .def_property_readonly("horizon", &OcpQp::horizon)
      .def_readwrite("dims", &OcpQp::dims)
      .def_readwrite("A", &OcpQp::A)
      .def_readwrite("B", &OcpQp::B)
      .def_readwrite("b", &OcpQp::b)
      .def_readwrite("Q", &OcpQp::Q)
      .def_readwrite("S", &OcpQp::S)
      .def_readwrite("R", &OcpQp::R)
      .def_readwrite("q", &OcpQp::q)
      .def_readwrite("r", &OcpQp::r)
      .def_readwrite("x_lb", &OcpQp::x_lb)
      .def_readwrite("x_ub", &OcpQp::x_ub)
      .def_readwrite("u_lb", &OcpQp::u_lb)
      .def_readwrite("u_ub", &OcpQp::u_ub)
      .def_readwrite("D", &OcpQp::D)
      .def_readwrite("E", &OcpQp::E)
      .def_readwrite("g_lb", &OcpQp::g_lb)
      .def_readwrite("g_ub", &OcpQp::g_ub)
      .def_readwrite("x0", &OcpQp::x0)
      .def("validate", &OcpQp::validate);

  py::class_<DenseQp>(m, "DenseQp",
                      "min ½zᵀHz + gᵀz s.t. A_eq z = b_eq, c_lb <= Cz <= c_ub, z_lb <= z <= z_ub.")
      .def(py::init<Index, Index, Index>(), py::arg("nz"), py::arg("n_eq") = 0,
           py::arg("n_ineq") = 0)
      .def_property_readonly("nz", &DenseQp::nz)
      .def_property_readonly("n_eq", &DenseQp::n_eq)
      .def_property_readonly("n_ineq", &DenseQp::n_ineq)
      .def_readwrite("H", &DenseQp::H)
      .def_readwrite("g", &DenseQp::g)
      .def_readwrite("A_eq", &DenseQp::A_eq)
      .def_readwrite("b_eq", &DenseQp::b_eq)
      .def_readwrite("C", &DenseQp::C)
      .def_readwrite("c_lb", &DenseQp::c_lb)
      .def_readwrite("c_ub", &DenseQp::c_ub)
      .def_readwrite("z_lb", &DenseQp::z_lb)
      .def_readwrite("z_ub", &DenseQp::z_ub)
      .def("validate", &DenseQp::validate);
}

/// Solver settings, solve info and the solution types.
void bind_qp_solutions(py::module_& m) {
  using namespace trackmpc::qp;

  py::enum_<Backend>(m, "QpBackend",
                     "QP solver behind a controller (TrackingMpcSettings/MpcForTrackingSettings "
                     ".backend); str names: dense_active_set, riccati_ipm, ocp_solver.")
      .value("DenseActiveSet", Backend::DenseActiveSet)
      .value("RiccatiIpm", Backend::RiccatiIpm)
      .value("OcpSolver", Backend::OcpSolver)
      .def_property_readonly("key", [](Backend b) { return std::string(to_string(b)); })
      .def_static(
          "from_key",
          [](const std::string& name) {
            Backend b = Backend::DenseActiveSet;
            if (!from_string(name, b)) {
              throw InvalidArgument("name",
                                    "expected dense_active_set, riccati_ipm or "
                                    "ocp_solver, got '" +
                                        name + "'");
            }
            return b;
          },
          py::arg("name"));

  py::enum_<Condensing>(m, "QpCondensing",
                        "How a controller's QP is condensed for the dense active set "
                        "(TrackingMpcSettings/MpcForTrackingSettings.condensing; docs/qp.md "
                        "'Condensing'); None is reported by the OcpQp backends, not a setting.")
      .value("Auto", Condensing::Auto)
      .value("Plain", Condensing::Plain)
      .value("Prestabilised", Condensing::Prestabilised)
      .value("None", Condensing::None)
      .def_property_readonly("key", [](Condensing c) { return std::string(to_string(c)); });

  py::class_<QpSettings>(m, "QpSettings")
      .def(py::init<>())
      .def_readwrite("max_iterations", &QpSettings::max_iterations)
      .def_readwrite("time_limit_us", &QpSettings::time_limit_us)
      .def_readwrite("tol_primal", &QpSettings::tol_primal)
      .def_readwrite("tol_dual", &QpSettings::tol_dual)
      .def_readwrite("tol_complementarity", &QpSettings::tol_complementarity)
      .def_readwrite("warm_start", &QpSettings::warm_start);

  py::class_<QpInfo>(m, "QpInfo")
      .def_readonly("status", &QpInfo::status)
      .def_readonly("iterations", &QpInfo::iterations)
      .def_readonly("objective", &QpInfo::objective)
      .def_readonly("primal_residual", &QpInfo::primal_residual)
      .def_readonly("dual_residual", &QpInfo::dual_residual)
      .def_readonly("solve_time_us", &QpInfo::solve_time_us)
      .def_readonly("condensing", &QpInfo::condensing);

  py::class_<DenseQpSolution>(m, "DenseQpSolution")
      .def(py::init<>())
      .def_readwrite("z", &DenseQpSolution::z)
      .def_readwrite("y_eq", &DenseQpSolution::y_eq)
      .def_readwrite("lam_c", &DenseQpSolution::lam_c)
      .def_readwrite("lam_z", &DenseQpSolution::lam_z);

  py::class_<OcpQpSolution>(m, "OcpQpSolution")
      .def(py::init([](const OcpQp& qp) {
             OcpQpSolution s;
             s.resize(qp);
             return s;
           }),
           py::arg("qp"))
      .def_readwrite("x", &OcpQpSolution::x)
      .def_readwrite("u", &OcpQpSolution::u)
      .def_readwrite("pi", &OcpQpSolution::pi)
      .def_readwrite("lam_x", &OcpQpSolution::lam_x)
      .def_readwrite("lam_u", &OcpQpSolution::lam_u)
      .def_readwrite("lam_g", &OcpQpSolution::lam_g);
}

/// Condensing and the dense active-set solver.
void bind_qp_solvers(py::module_& m) {
  using namespace trackmpc::qp;

  py::class_<Condenser>(m, "Condenser", "Condensing of an OcpQp into a DenseQp over the inputs.")
      .def(py::init<const OcpQp&>(), py::arg("ocp"))
      .def(
          "make_dense",
          [](Condenser& c, const OcpQp& ocp) {
            DenseQp d;
            c.make_dense(ocp, d);
            return d;
          },
          py::arg("ocp"), "A new, completely filled DenseQp.")
      .def("update", &Condenser::update, py::arg("ocp"), py::arg("dense"),
           "Refresh the per-sample data of `dense` (x0, q, r, b, bounds) in place.")
      .def(
          "expand",
          [](Condenser& c, const OcpQp& ocp, const DenseQpSolution& s) {
            OcpQpSolution out;
            out.resize(ocp);
            c.expand(ocp, s, out);
            return out;
          },
          py::arg("ocp"), py::arg("solution"), "States and OCP multipliers of a dense solution.")
      .def_property_readonly("nz", &Condenser::nz)
      .def_property_readonly("n_ineq", &Condenser::n_ineq);

  py::class_<DenseActiveSetSolver>(m, "DenseActiveSetSolver",
                                   "Dual active-set solver for strictly convex dense QPs.")
      .def(py::init<const DenseQp&, const QpSettings&>(), py::arg("qp"),
           py::arg("settings") = QpSettings{})
      .def("solve", &DenseActiveSetSolver::solve, py::arg("qp"),
           "Solve with the vectors of `qp`; returns a Status.")
      .def("update_matrices", &DenseActiveSetSolver::update_matrices, py::arg("qp"))
      .def_property_readonly("solution", &DenseActiveSetSolver::solution,
                             py::return_value_policy::copy)
      .def_property_readonly("info", &DenseActiveSetSolver::info, py::return_value_policy::copy)
      .def_property_readonly("certificate", &DenseActiveSetSolver::certificate,
                             py::return_value_policy::copy)
      .def("set_warm_start", &DenseActiveSetSolver::set_warm_start, py::arg("guess"))
      .def("reset_warm_start", &DenseActiveSetSolver::reset_warm_start)
      .def_property_readonly("working_set_size", &DenseActiveSetSolver::working_set_size);
}

}  // namespace

void bind_qp(py::module_& m) {
  bind_qp_problems(m);
  bind_qp_solutions(m);
  bind_qp_solvers(m);
}

}  // namespace trackmpc::python
