// Python bindings of the sets layer: LpSolver, Polyhedron, Polygon, invariant sets.
#include <optional>

#include "bindings.hpp"
#include "trackmpc/sets.hpp"

namespace trackmpc::python {

namespace {

/// The LP solver: status, result, settings and solver.
void bind_lp(py::module_& m) {
  using namespace trackmpc::sets;

  py::enum_<LpStatus>(m, "LpStatus", "Outcome of an LP (returned, never raised).")
      .value("Optimal", LpStatus::Optimal)
      .value("Infeasible", LpStatus::Infeasible)
      .value("Unbounded", LpStatus::Unbounded)
      .value("Error", LpStatus::Error)
      .def_property_readonly("text", [](LpStatus s) { return std::string(to_string(s)); });

  py::class_<LpResult>(m, "LpResult", "Result of one LP.")
      .def_readonly("status", &LpResult::status)
      .def_readonly("x", &LpResult::x, "Minimiser (maximiser); empty unless optimal.")
      .def_readonly("objective", &LpResult::objective,
                    "c'x at the solution; +inf infeasible, -inf unbounded (swapped for maximize).")
      .def_readonly("dual", &LpResult::dual,
                    "Multipliers: one per inequality row (>= 0), then one per equality row.")
      .def("__repr__", [](const LpResult& r) {
        return "LpResult(status=" + std::string(to_string(r.status)) +
               ", objective=" + std::to_string(r.objective) + ")";
      });

  py::class_<LpSettings>(m, "LpSettings", "LpSolver settings (Clp tolerances, iteration cap).")
      .def(py::init<>())
      .def_readwrite("primal_tolerance", &LpSettings::primal_tolerance)
      .def_readwrite("dual_tolerance", &LpSettings::dual_tolerance)
      .def_readwrite("max_iterations", &LpSettings::max_iterations);

  py::class_<LpSolver>(m, "LpSolver",
                       "minimise c'x s.t. A x <= b, A_eq x = b_eq, lb <= x <= ub (COIN-OR Clp).")
      .def(py::init<const LpSettings&>(), py::arg("settings") = LpSettings{})
      .def(
          "solve",
          [](LpSolver& s, const Vector& c, const Matrix& A, const Vector& b, const Matrix& A_eq,
             const Vector& b_eq, const Vector& lb,
             const Vector& ub) { return s.solve(c, A, b, A_eq, b_eq, lb, ub); },
          py::arg("c"), py::arg("A"), py::arg("b"), py::arg("A_eq") = Matrix(),
          py::arg("b_eq") = Vector(), py::arg("lb") = Vector(), py::arg("ub") = Vector(),
          "One-shot LP; empty A/A_eq mean no such rows, empty lb/ub mean -inf/+inf.")
      .def(
          "load",
          [](LpSolver& s, const Matrix& A, const Vector& b, const Matrix& A_eq, const Vector& b_eq,
             const Vector& lb, const Vector& ub) { s.load(A, b, A_eq, b_eq, lb, ub); },
          py::arg("A"), py::arg("b"), py::arg("A_eq") = Matrix(), py::arg("b_eq") = Vector(),
          py::arg("lb") = Vector(), py::arg("ub") = Vector())
      .def(
          "minimize", [](LpSolver& s, const Vector& c) { return s.minimize(c); }, py::arg("c"))
      .def(
          "maximize", [](LpSolver& s, const Vector& c) { return s.maximize(c); }, py::arg("c"))
      .def("set_upper", &LpSolver::set_upper, py::arg("row"), py::arg("value"))
      .def("upper", &LpSolver::upper, py::arg("row"))
      .def(
          "add_rows", [](LpSolver& s, const Matrix& A, const Vector& b) { s.add_rows(A, b); },
          py::arg("A_new"), py::arg("b_new"))
      .def_property_readonly("num_variables", &LpSolver::num_variables)
      .def_property_readonly("num_inequalities", &LpSolver::num_inequalities)
      .def_property_readonly("num_equalities", &LpSolver::num_equalities);
}

/// ChebyshevBall (Polyhedron.chebyshev_center's result) and Polygon.
void bind_polygon(py::module_& m) {
  using namespace trackmpc::sets;

  py::class_<ChebyshevBall>(m, "ChebyshevBall")
      .def_readonly("center", &ChebyshevBall::center)
      .def_readonly("radius", &ChebyshevBall::radius);

  py::class_<Polygon>(m, "Polygon", "Convex polygon, vertices counter-clockwise (2xK).")
      .def(py::init([](const Matrix& V) { return Polygon(V); }), py::arg("vertices"))
      .def_static(
          "convex_hull", [](const Matrix& P, double tol) { return Polygon::convex_hull(P, tol); },
          py::arg("points"), py::arg("tol") = 1e-9,
          "Convex hull of the columns of a 2xK array: strict vertices only, counter-clockwise from "
          "the lowest; points closer than tol merged, vertices within tol of their neighbours' "
          "segment dropped.")
      .def_property_readonly("vertices", &Polygon::vertices, "2xK numpy array, counter-clockwise.")
      .def_property_readonly("num_vertices", &Polygon::num_vertices)
      .def("area", &Polygon::area)
      .def(
          "contains",
          [](const Polygon& p, const Vector& x, double tol) { return p.contains(x, tol); },
          py::arg("x"), py::arg("tol") = 1e-9)
      .def("to_polyhedron", &Polygon::to_polyhedron)
      .def("__repr__", [](const Polygon& p) {
        return "Polygon(" + std::to_string(p.num_vertices()) + " vertices, area " +
               std::to_string(p.area()) + ")";
      });
}

/// Polyhedron (H-representation).
void bind_polyhedron(py::module_& m) {
  using namespace trackmpc::sets;

  py::class_<Polyhedron>(m, "Polyhedron", "{x : H x <= h, H_eq x = h_eq} (H-representation).")
      .def(py::init([](const Matrix& H, const Vector& h, const Matrix& H_eq, const Vector& h_eq) {
             return Polyhedron(H, h, H_eq, h_eq);
           }),
           py::arg("H"), py::arg("h"), py::arg("H_eq") = Matrix(), py::arg("h_eq") = Vector())
      .def_static("universe", &Polyhedron::universe, py::arg("dim"))
      .def_static(
          "box", [](const Vector& lo, const Vector& hi) { return Polyhedron::box(lo, hi); },
          py::arg("lower"), py::arg("upper"))
      .def_static("cartesian_product", &Polyhedron::cartesian_product, py::arg("P1"), py::arg("P2"))
      .def_property_readonly("dim", &Polyhedron::dim)
      .def_property_readonly("num_constraints", &Polyhedron::num_constraints)
      .def_property_readonly("num_equalities", &Polyhedron::num_equalities)
      .def_property_readonly("H", &Polyhedron::H)
      .def_property_readonly("h", &Polyhedron::h)
      .def_property_readonly("H_eq", &Polyhedron::H_eq)
      .def_property_readonly("h_eq", &Polyhedron::h_eq)
      .def("intersect", &Polyhedron::intersect, py::arg("other"))
      .def(
          "affine_preimage",
          [](const Polyhedron& P, const Matrix& M, const Vector& t) {
            return P.affine_preimage(M, t);
          },
          py::arg("M"), py::arg("t"), "{x : M x + t in P}.")
      .def(
          "affine_image",
          [](const Polyhedron& P, const Matrix& M, const Vector& t) {
            return P.affine_image(M, t);
          },
          py::arg("M"), py::arg("t"), "{M x + t : x in P} for invertible M.")
      .def(
          "translate", [](const Polyhedron& P, const Vector& t) { return P.translate(t); },
          py::arg("t"))
      .def(
          "scale",
          [](const Polyhedron& P, double lambda, const std::optional<Vector>& center) {
            return center ? P.scale(lambda, *center) : P.scale(lambda);
          },
          py::arg("lam"), py::arg("center") = std::nullopt, "center + lam (P - center).")
      .def(
          "contains",
          [](const Polyhedron& P, const Vector& x, double tol) { return P.contains(x, tol); },
          py::arg("x"), py::arg("tol") = 1e-9)
      .def("is_empty", &Polyhedron::is_empty)
      .def("is_bounded", &Polyhedron::is_bounded)
      .def("chebyshev_center", &Polyhedron::chebyshev_center)
      .def(
          "support", [](const Polyhedron& P, const Vector& d) { return P.support(d); },
          py::arg("direction"))
      .def("remove_redundant", &Polyhedron::remove_redundant, py::arg("tol") = 1e-9,
           py::call_guard<py::gil_scoped_release>())
      .def("is_subset_of", &Polyhedron::is_subset_of, py::arg("other"), py::arg("tol") = 1e-7)
      .def("equals", &Polyhedron::equals, py::arg("other"), py::arg("tol") = 1e-7)
      .def("project_2d", &Polyhedron::project_2d, py::arg("i"), py::arg("j"),
           py::call_guard<py::gil_scoped_release>(),
           "Exact projection onto coordinates (i, j) as a Polygon.")
      .def("vertices_2d", &Polyhedron::vertices_2d)
      .def("project", &Polyhedron::project, py::arg("coords"),
           py::call_guard<py::gil_scoped_release>(), "Fourier-Motzkin projection.")
      .def("__repr__", [](const Polyhedron& P) {
        return "Polyhedron(dim=" + std::to_string(P.dim()) +
               ", inequalities=" + std::to_string(P.num_constraints()) +
               ", equalities=" + std::to_string(P.num_equalities()) + ")";
      });
}

/// Maximal invariant sets.
void bind_invariant_sets(py::module_& m) {
  using namespace trackmpc::sets;

  py::class_<InvariantSetResult>(m, "InvariantSetResult")
      .def_readonly("set", &InvariantSetResult::set)
      .def_readonly("iterations", &InvariantSetResult::iterations);

  m.def(
      "maximal_invariant_set",
      [](const Matrix& A_cl, const Polyhedron& X, int max_iterations, double tol) {
        py::gil_scoped_release release;
        return maximal_invariant_set(A_cl, X, max_iterations, tol);
      },
      py::arg("A_cl"), py::arg("X"), py::arg("max_iterations") = 200, py::arg("tol") = 1e-9,
      "Maximal admissible invariant set of x+ = A_cl x in X (Gilbert-Tan, theory.md A.2).");
  m.def(
      "is_invariant",
      [](const Matrix& A_cl, const Polyhedron& P, double tol) {
        return is_invariant(A_cl, P, tol);
      },
      py::arg("A_cl"), py::arg("P"), py::arg("tol") = 1e-7);
}

}  // namespace

void bind_sets(py::module_& m) {
  bind_lp(m);
  bind_polygon(m);
  bind_polyhedron(m);
  bind_invariant_sets(m);
}

}  // namespace trackmpc::python
