#pragma once
// Private: the mpc layer's handle on the project's dense QP solver (qp::DenseActiveSetSolver,
// a hot-started dual active-set method). One place to adapt if the solver interface changes.
#include <memory>

#include "trackmpc/qp/dense_solver.hpp"
#include "trackmpc/qp/problem.hpp"

namespace trackmpc::mpc::detail {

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

}  // namespace trackmpc::mpc::detail
