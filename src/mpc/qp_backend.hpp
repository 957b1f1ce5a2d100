#pragma once
// Private: the controllers' QP solver, chosen by the settings' `backend` (qp::Backend, set-up
// only). Every controller poses its QP as a qp::OcpQp, condenses it (qp::Condenser) and gives
// both to QpBackend, which owns the chosen solver and the per-sample maps p → QP data:
//
//   DenseActiveSet  the condensed QP's vectors by ParametricUpdate, DenseActiveSetSolver
//   RiccatiIpm      the OcpQp's per-sample data by OcpParametricUpdate, RiccatiIpm
//   OcpSolver       the same OcpQp data, OcpSolver (its own condensing and active set, the IPM
//                   within the call when the active set fails)
//
// Whatever the backend, z() is the solution in the condensed layout z = (u_0, ..., u_{N−1})
// (Condenser::input_offset), so the controllers read u(0..N−1), θ and epigraph variables the
// same way. info() carries the status, iterations and the KKT residuals the solver recomputed
// on its own QP (the condensed one for the active set, the OcpQp for the IPM).
#include <algorithm>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mpc/auto_choice.hpp"
#include "mpc/parametric.hpp"
#include "mpc/terminal_coordinates.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/timer.hpp"
#include "trackmpc/mpc/controller.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/ocp_solver.hpp"
#include "trackmpc/qp/problem.hpp"
#include "trackmpc/qp/riccati_ipm.hpp"

namespace trackmpc::mpc::detail {

/// The steady-state target's handle on the dense active-set solver (its QPs are small and
/// dense; they stay on this solver whatever the controllers' backend).
class DenseBackend {
 public:
  /// Allocates; throws what the solver throws (e.g. H not positive definite).
  void setup(const qp::DenseQp& qp, const qp::QpSettings& settings) {
    solver_ = std::make_unique<qp::DenseActiveSetSolver>(qp, settings);
  }
  bool is_set_up() const noexcept { return solver_ != nullptr; }
  /// Real-time safe.
  Status solve(const qp::DenseQp& qp) noexcept {
    if (!solver_) return Status::NotSetUp;
    return solver_->solve(qp);
  }
  const Vector& z() const noexcept { return solver_->solution().z; }
  const qp::DenseQpSolution& solution() const noexcept { return solver_->solution(); }
  int iterations() const noexcept { return solver_ ? solver_->info().iterations : 0; }
  const qp::QpInfo& info() const noexcept { return solver_->info(); }
  void reset_warm_start() noexcept {
    if (solver_) solver_->reset_warm_start();
  }

 private:
  std::unique_ptr<qp::DenseActiveSetSolver> solver_;
};

/// The controllers' QP solver (settings.backend).
class QpBackend {
 public:
  /// Set-up (allocates; throws what the chosen solver throws, e.g. H not positive definite).
  /// `ocp` holds the controller's matrices, `condenser`/`dense` its (plain) condensation;
  /// `fill(p)` writes the OcpQp's per-sample data for the parameter p (n_p entries), affine in p.
  /// `condensing` applies to DenseActiveSet (Auto or Plain for the other backends), and so do
  /// `coordinates` (with plain condensing; TerminalState otherwise, or when the QP has no
  /// terminal-state coordinates, throws InvalidArgument naming settings.qp_coordinates).
  void setup(qp::Backend kind, qp::Condensing condensing, qp::OcpQp& ocp, qp::Condenser& condenser,
             qp::DenseQp& dense, const qp::QpSettings& settings, Index n_p,
             const std::function<void(const Vector&)>& fill,
             QpCoordinates coordinates = QpCoordinates::Inputs) {
    if (kind != qp::Backend::DenseActiveSet && kind != qp::Backend::RiccatiIpm &&
        kind != qp::Backend::OcpSolver) {
      throw InvalidArgument("settings.backend",
                            "expected DenseActiveSet, RiccatiIpm or OcpSolver, got " +
                                std::to_string(static_cast<int>(kind)));
    }
    check_condensing(kind, condensing);
    kind_ = kind;
    const Index N = ocp.horizon();
    u_offset_.resize(static_cast<std::size_t>(N));
    for (Index k = 0; k < N; ++k)
      u_offset_[static_cast<std::size_t>(k)] = condenser.input_offset(k);
    z_ = Vector::Zero(condenser.nz());
    if (kind == qp::Backend::DenseActiveSet) {
      if (setup_dense(condensing, ocp, condenser, dense, settings, n_p, fill, coordinates)) return;
      kind = kind_ = qp::Backend::RiccatiIpm;  // Auto chose the sparse path (auto_sparse_)
    }
    if (coordinates == QpCoordinates::TerminalState)
      not_terminal("needs the dense_active_set backend");
    info_.condensing = qp::Condensing::None;
    ocp_map_.build(ocp, n_p, fill);
    if (kind == qp::Backend::RiccatiIpm) {
      ipm_ = std::make_unique<qp::RiccatiIpm>(ocp, settings);
    } else {
      ocp_solver_ = std::make_unique<qp::OcpSolver>(ocp, settings);
    }
  }

  /// Real-time safe: the QP data for parameter p, then one (hot-started) solve.
  Status solve(const VectorCRef& p, qp::OcpQp& ocp, qp::DenseQp& dense) noexcept {
    Status st = Status::NotSetUp;
    switch (kind_) {
      case qp::Backend::DenseActiveSet:
        if (!active_set_) return Status::NotSetUp;
        if (terminal_) {
          terminal_map_.apply(p);
          st = active_set_->solve(terminal_map_.qp());
          if (st == Status::Optimal) terminal_map_.recover(active_set_->solution().z, z_);
          return note(st, active_set_->info());
        }
        if (!prestabilised_) {
          dense_map_.apply(p, dense);
          return note(active_set_->solve(dense), active_set_->info());
        }
        dense_map_.apply(p, dense_v_);
        st = active_set_->solve(dense_v_);
        if (st == Status::Optimal) {
          ocp_map_.apply(p, ocp);  // x0 and the offsets b of this sample, for the recursion
          pre_.recover(ocp, condenser_v_, active_set_->solution().z, z_);
        }
        return note(st, active_set_->info());
      case qp::Backend::RiccatiIpm:
        if (!ipm_) return Status::NotSetUp;
        ocp_map_.apply(p, ocp);
        st = gather(solve_ipm(ocp), *ipm_);
        return note(st, ipm_info_);
      case qp::Backend::OcpSolver:
        if (!ocp_solver_) return Status::NotSetUp;
        ocp_map_.apply(p, ocp);
        st = gather(ocp_solver_->solve(ocp), *ocp_solver_);
        return note(st, ocp_solver_->info());
    }
    return Status::NotSetUp;
  }

  /// Set-up: the condensed QP's vectors for parameter p written into `dense` (the dense active
  /// set backend only; false otherwise). For the parametric QP of explicit MPC.
  bool fill_dense(const VectorCRef& p, qp::DenseQp& dense) const {
    if (kind_ != qp::Backend::DenseActiveSet || !active_set_ || prestabilised_) return false;
    // (with terminal-state coordinates dense_map_ still maps p to the plain QP's vectors)
    dense_map_.apply(p, dense);
    return true;
  }

  /// The last solution in the condensed layout (valid after an Optimal solve).
  const Vector& z() const noexcept {
    return kind_ == qp::Backend::DenseActiveSet && !prestabilised_ && !terminal_
               ? active_set_->solution().z
               : z_;
  }
  /// The last solve's info, with the condensing used.
  const qp::QpInfo& info() const noexcept { return info_; }
  /// What set-up chose: Plain or Prestabilised (DenseActiveSet), None (the OcpQp backends).
  qp::Condensing condensing() const noexcept { return info_.condensing; }
  /// Inequality rows of the QP this backend solves: the pre-stabilised one's when set-up chose
  /// it (its bounded inputs are general rows, N·m more), else those of the plain `dense`.
  Index solved_rows(const qp::DenseQp& dense) const noexcept {
    return prestabilised_ ? dense_v_.n_ineq()
           : terminal_    ? terminal_map_.qp().n_ineq()
                          : dense.n_ineq();
  }
  /// The coordinates set-up chose: TerminalState or Inputs.
  QpCoordinates coordinates() const noexcept {
    return terminal_ ? QpCoordinates::TerminalState : QpCoordinates::Inputs;
  }
  /// The estimated condition number of the plain condensed Hessian (DenseActiveSet with
  /// Auto; 0 when not estimated).
  double plain_condition() const noexcept { return plain_condition_; }
  /// Why Auto chose the sparse path (AutoReason::None: it did not, or the condensing was set).
  AutoReason auto_reason() const noexcept { return auto_reason_; }
  int iterations() const noexcept { return info().iterations; }
  /// The solver that runs: settings.backend, or RiccatiIpm when Auto chose the sparse path.
  qp::Backend kind() const noexcept { return kind_; }
  /// Real-time safe: the next solve starts cold.
  void reset_warm_start() noexcept {
    if (active_set_) active_set_->reset_warm_start();
    if (ipm_) ipm_->reset_warm_start();
    if (ocp_solver_) ocp_solver_->reset_warm_start();
  }

 private:
  // A warm-started IPM solve that ends in NumericalFailure or MaxIterations is repeated from a
  // cold start within the call (with the rest of the time budget): the shifted previous
  // solution can be a poor start (seen once in 1000 closed-loop steps of the disturbance test,
  // where the cold start then converged in 13 iterations). info() sums both solves' iterations.
  Status solve_ipm(const qp::OcpQp& ocp) noexcept {
    const Stopwatch watch;
    Status st = ipm_->solve(ocp);
    ipm_info_ = ipm_->info();
    qp::QpSettings& s = ipm_->settings();
    if ((st == Status::NumericalFailure || st == Status::MaxIterations) && s.warm_start) {
      const double limit = s.time_limit_us;
      if (limit > 0.0) s.time_limit_us = std::max(1e-3, limit - watch.elapsed_us());
      const int first = ipm_info_.iterations;
      ipm_->reset_warm_start();
      st = ipm_->solve(ocp);
      s.time_limit_us = limit;
      ipm_info_ = ipm_->info();
      ipm_info_.iterations += first;
    }
    ipm_info_.solve_time_us = watch.elapsed_us();
    return st;
  }

  // After the solve (OcpSolver's solution() switches between its two methods' solutions).
  template <class Solver>
  Status gather(Status st, const Solver& solver) noexcept {
    if (st == Status::Optimal) {
      const qp::OcpQpSolution& sol = solver.solution();
      for (std::size_t k = 0; k < u_offset_.size(); ++k) {
        z_.segment(u_offset_[k], sol.u[k].size()) = sol.u[k];
      }
    }
    return st;
  }

  static void check_condensing(qp::Backend kind, qp::Condensing c) {
    const bool dense = kind == qp::Backend::DenseActiveSet;
    if (c == qp::Condensing::Auto || c == qp::Condensing::Plain ||
        (dense && c == qp::Condensing::Prestabilised)) {
      return;
    }
    throw InvalidArgument("settings.condensing",
                          std::string("expected auto, plain or prestabilised") +
                              (dense ? ""
                                     : " (prestabilised with the dense_active_set backend "
                                       "only)") +
                              ", got " + qp::to_string(c));
  }

  // The DenseActiveSet backend on the plain condensed QP, or on the pre-stabilised one when
  // asked or (Auto) when the plain Hessian's estimated condition number exceeds kAutoCondition.
  // With Auto (and coordinates other than TerminalState) the sparse path may be chosen instead
  // (auto_choice.hpp): then nothing dense is set up and false is returned.
  bool setup_dense(qp::Condensing condensing, qp::OcpQp& ocp, qp::Condenser& condenser,
                   qp::DenseQp& dense, const qp::QpSettings& settings, Index n_p,
                   const std::function<void(const Vector&)>& fill, QpCoordinates coordinates) {
    const bool automatic = condensing == qp::Condensing::Auto;
    const bool may_go_sparse = automatic && coordinates != QpCoordinates::TerminalState;
    if (automatic) {
      plain_condition_ = qp::condition_estimate(dense.H);
      condensing =
          plain_condition_ > kAutoCondition ? qp::Condensing::Prestabilised : qp::Condensing::Plain;
      if (condensing == qp::Condensing::Prestabilised && may_go_sparse &&
          sparse_by_memory(condensed_sizes(ocp, dense))) {
        return choose_sparse(AutoReason::Memory);
      }
    }
    prestabilised_ = condensing == qp::Condensing::Prestabilised;
    info_.condensing = condensing;
    if (!prestabilised_) {
      dense_map_.build(ocp, condenser, dense, n_p, fill);
      terminal_ = coordinates != QpCoordinates::Inputs &&
                  use_terminal(coordinates, ocp, condenser, dense, n_p, fill);
      active_set_ = std::make_unique<qp::DenseActiveSetSolver>(
          terminal_ ? terminal_map_.qp() : dense, settings);
      return true;
    }
    if (coordinates == QpCoordinates::TerminalState) not_terminal("needs plain condensing");
    pre_ = qp::Prestabiliser(ocp, ocp_v_);
    condenser_v_ = qp::Condenser(ocp_v_, dense_v_);
    if (automatic) {
      pre_condition_ = qp::condition_estimate(dense_v_.H);
      if (may_go_sparse && pre_condition_ > kAutoCondition) {
        pre_ = qp::Prestabiliser();  // release the pre-stabilised condensation
        ocp_v_ = qp::OcpQp();
        condenser_v_ = qp::Condenser();
        dense_v_ = qp::DenseQp();
        prestabilised_ = false;
        return choose_sparse(AutoReason::Conditioning);
      }
    }
    dense_map_.build(ocp_v_, condenser_v_, dense_v_, n_p, [&](const Vector& p) {
      fill(p);
      pre_.update(ocp, ocp_v_);
    });
    active_set_ = std::make_unique<qp::DenseActiveSetSolver>(dense_v_, settings);
    ocp_map_.build(ocp, n_p, fill);
    return true;
  }

  bool choose_sparse(AutoReason why) noexcept {
    auto_reason_ = why;
    return false;
  }

  [[noreturn]] static void not_terminal(const std::string& why) {
    throw InvalidArgument("settings.qp_coordinates", "terminal state coordinates " + why);
  }

  // Builds the terminal-state coordinates and says whether to use them: always when asked
  // (TerminalState), for Auto when at least 3·n_N variables (n_N = dim x_N) and the rows' bands
  // shrink to <= 60 % and the Hessian's
  // estimated condition number stays below max(100·plain, 1e6) (QpCoordinates::Auto).
  bool use_terminal(QpCoordinates coordinates, qp::OcpQp& ocp, qp::Condenser& condenser,
                    qp::DenseQp& dense, Index n_p, const std::function<void(const Vector&)>& fill) {
    const bool forced = coordinates == QpCoordinates::TerminalState;
    if (!terminal_map_.build(ocp, condenser, dense, n_p, fill)) {
      if (forced) not_terminal("need more inputs than terminal states, independent in x(N)");
      return false;
    }
    if (forced) return true;
    const qp::DenseQp& t = terminal_map_.qp();
    bool use = t.nz() >= 3 * (t.nz() - terminal_map_.n_kept()) &&
               10 * TerminalCoordinates::band_width_sum(t.C) <=
                   6 * TerminalCoordinates::band_width_sum(dense.C);
    if (use) {
      if (plain_condition_ == 0.0) plain_condition_ = qp::condition_estimate(dense.H);
      use = qp::condition_estimate(t.H) <= std::max(100.0 * plain_condition_, 1e6);
    }
    if (!use) terminal_map_ = TerminalCoordinates();
    return use;
  }

  Status note(Status st, const qp::QpInfo& solver_info) noexcept {
    const qp::Condensing c = info_.condensing;
    info_ = solver_info;
    info_.condensing = c;
    return st;
  }

  qp::Backend kind_ = qp::Backend::DenseActiveSet;
  bool prestabilised_ = false;
  bool terminal_ = false;  // terminal-state coordinates (terminal_map_)
  TerminalCoordinates terminal_map_;
  double plain_condition_ = 0.0;
  double pre_condition_ = 0.0;
  AutoReason auto_reason_ = AutoReason::None;
  qp::Prestabiliser pre_;
  qp::OcpQp ocp_v_;
  qp::Condenser condenser_v_;
  qp::DenseQp dense_v_;
  qp::QpInfo info_;
  ParametricUpdate dense_map_;
  OcpParametricUpdate ocp_map_;
  std::unique_ptr<qp::DenseActiveSetSolver> active_set_;
  std::unique_ptr<qp::RiccatiIpm> ipm_;
  std::unique_ptr<qp::OcpSolver> ocp_solver_;
  std::vector<Index> u_offset_;
  Vector z_;
  qp::QpInfo ipm_info_;
};

}  // namespace trackmpc::mpc::detail
