// Maximal admissible invariant sets by the Gilbert–Tan iteration (theory.md A.2).
#include "trackmpc/sets/invariant.hpp"

#include <cmath>
#include <sstream>
#include <vector>

#include "sets_detail.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/progress.hpp"
#include "trackmpc/sets/lp_solver.hpp"

namespace trackmpc::sets {

namespace {

void check_closed_loop(MatrixCRef A_cl, const Polyhedron& P, const std::string& set_name) {
  check_square(A_cl, "A_cl");
  check_finite(A_cl, "A_cl");
  if (A_cl.rows() != P.dim()) {
    throw DimensionError("A_cl", "expected a " + shape_string(P.dim(), P.dim()) +
                                     " matrix (the dimension of " + set_name + "), got " +
                                     shape_string(A_cl.rows(), A_cl.cols()));
  }
}

}  // namespace

InvariantSetResult maximal_invariant_set(MatrixCRef A_cl, const Polyhedron& X, int max_iterations,
                                         double tol) {
  check_closed_loop(A_cl, X, "X");
  if (max_iterations < 0) {
    throw InvalidArgument("max_iterations",
                          "expected a non-negative count, got " + std::to_string(max_iterations));
  }
  if (!(tol > 0) || !std::isfinite(tol)) {
    throw InvalidArgument("tol", "expected a positive finite tolerance");
  }
  if (X.is_empty()) {
    throw InfeasibleError("maximal_invariant_set: the constraint set X is empty");
  }
  const Index n = X.dim();
  // X = {F x <= g}: its irredundant unit-norm rows, equalities as two inequalities.
  const Polyhedron X0 = X.remove_redundant(tol);
  const Index mi = X0.num_constraints(), me = X0.num_equalities();
  Matrix F(mi + 2 * me, n);
  F << X0.H(), X0.H_eq(), -X0.H_eq();
  Vector g(F.rows());
  g << X0.h(), X0.h_eq(), -X0.h_eq();

  // O_t's rows, kept both in the warm-started LP and here for the final polyhedron.
  std::vector<Matrix> blocks{F};
  std::vector<Vector> rhs{g};
  LpSolver lp;
  lp.load(F, g);
  Matrix Apow = A_cl;  // A_cl^{t+1}
  bool unbounded_seen = false;
  for (int t = 0;; ++t) {
    const Matrix G = F * Apow;
    std::vector<Index> violated;
    unbounded_seen = false;
    for (Index i = 0; i < G.rows(); ++i) {
      if (progress_enabled()) {
        Index rows = 0;
        for (const Matrix& b : blocks) rows += b.rows();
        report_progress("iteration " + std::to_string(t + 1) + ", LP " + std::to_string(i + 1) +
                        " of " + std::to_string(G.rows()) + ", " + std::to_string(rows) + " rows");
      }
      const LpResult r = lp.maximize(G.row(i).transpose());
      if (r.status == LpStatus::Infeasible) {
        std::ostringstream os;
        os << "maximal_invariant_set: the maximal invariant set is empty (O_" << t
           << " has no point); X must contain a point whose whole trajectory under A_cl stays "
              "in X (for a Schur A_cl: the origin)";
        throw InfeasibleError(os.str());
      }
      if (r.status == LpStatus::Unbounded) {
        unbounded_seen = true;
        violated.push_back(i);
      } else if (r.status == LpStatus::Optimal) {
        if (r.objective > g(i) + tol) violated.push_back(i);
      } else {
        detail::throw_lp_error("maximal_invariant_set", r.status);
      }
    }
    if (violated.empty()) {
      Index rows = 0;
      for (const Matrix& b : blocks) rows += b.rows();
      Matrix H(rows, n);
      Vector h(rows);
      Index offset = 0;
      for (size_t k = 0; k < blocks.size(); ++k) {
        H.middleRows(offset, blocks[k].rows()) = blocks[k];
        h.segment(offset, blocks[k].rows()) = rhs[k];
        offset += blocks[k].rows();
      }
      return InvariantSetResult{Polyhedron(H, h).remove_redundant(tol), t};
    }
    if (t >= max_iterations) {
      std::ostringstream os;
      os << "maximal_invariant_set: not finitely determined after " << max_iterations
         << " iterations; tighten with lambda < 1 or check that A_cl is Schur";
      if (unbounded_seen) {
        os << " (O_t is still unbounded: X must be bounded or (A_cl, X's rows) observable)";
      }
      throw NumericalError(os.str());
    }
    Matrix Gv(static_cast<Index>(violated.size()), n);
    Vector gv(Gv.rows());
    for (size_t k = 0; k < violated.size(); ++k) {
      Gv.row(static_cast<Index>(k)) = G.row(violated[k]);
      gv(static_cast<Index>(k)) = g(violated[k]);
    }
    lp.add_rows(Gv, gv);
    blocks.push_back(Gv);
    rhs.push_back(gv);
    Apow = A_cl * Apow;
  }
}

bool is_invariant(MatrixCRef A_cl, const Polyhedron& P, double tol) {
  check_closed_loop(A_cl, P, "P");
  if (!(tol >= 0) || !std::isfinite(tol)) {
    throw InvalidArgument("tol", "expected a non-negative finite tolerance");
  }
  LpSolver lp = detail::make_lp(P);
  auto holds = [&](const Eigen::RowVectorXd& row, double bound) {
    const Eigen::RowVectorXd rowA = row * A_cl;
    const LpResult r = lp.maximize(rowA.transpose());
    if (r.status == LpStatus::Infeasible) return true;  // empty P
    if (r.status == LpStatus::Unbounded) return false;
    if (r.status != LpStatus::Optimal) detail::throw_lp_error("is_invariant", r.status);
    return r.objective <= bound + tol * std::max(1.0, row.norm());
  };
  for (Index i = 0; i < P.num_constraints(); ++i) {
    if (!holds(P.H().row(i), P.h()(i))) return false;
  }
  for (Index i = 0; i < P.num_equalities(); ++i) {
    if (!holds(P.H_eq().row(i), P.h_eq()(i)) || !holds(-P.H_eq().row(i), -P.h_eq()(i))) {
      return false;
    }
  }
  return true;
}

}  // namespace trackmpc::sets
