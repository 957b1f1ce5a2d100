#pragma once
// Private: the per-sample vectors of the condensed QP as an affine function of the sample's
// parameters p (state, reference / setpoint, disturbance estimate).
//
// Every per-sample datum of the OcpQps built here (x0, the linear cost terms, the dynamics
// offsets B_d d̂ and the constraint bounds) is affine in p, and so are the condensed gradient
// and bounds that qp::Condenser::update() computes from them. At set-up the map is read off the
// Condenser itself (one update() for p = 0 and one per unit vector of p); per sample it costs one
// matrix-vector product, which replaces the stage-wise OcpQp refill and Condenser::update()
// (the tests check both agree to rounding).
#include <functional>
#include <vector>

#include "trackmpc/core/types.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/problem.hpp"

namespace trackmpc::mpc::detail {

class ParametricUpdate {
 public:
  /// `fill(p)` writes the OcpQp's per-sample data for parameter p (set-up only; allocates).
  void build(qp::OcpQp& ocp, qp::Condenser& condenser, qp::DenseQp& dense, Index n_p,
             const std::function<void(const Vector&)>& fill);
  /// Real-time safe: dense.g, dense.c_lb, dense.c_ub for parameter p.
  void apply(const VectorCRef& p, qp::DenseQp& dense) const noexcept {
    dense.g = g0_;
    dense.g.noalias() += Gg_ * p;
    dense.c_lb = lb0_;
    dense.c_lb.noalias() += Gl_ * p;
    dense.c_ub = ub0_;
    dense.c_ub.noalias() += Gu_ * p;
  }
  Index n_p() const noexcept { return Gg_.cols(); }

 private:
  Vector g0_, lb0_, ub0_;
  Matrix Gg_, Gl_, Gu_;
};

/// The same affine map for the OcpQp's own per-sample data (x0, b, q, r and every bound), for the
/// backends that solve the OcpQp rather than its condensed form (qp::RiccatiIpm, qp::OcpSolver).
/// Only the entries that depend on p are stored (a handful per stage: x0, the linear costs, the
/// reference-dependent terminal rows); the others keep the values fill(0) gave them.
class OcpParametricUpdate {
 public:
  /// `fill(p)` as for ParametricUpdate::build (set-up only; allocates). Leaves the data of p = 0.
  void build(qp::OcpQp& ocp, Index n_p, const std::function<void(const Vector&)>& fill);
  /// Real-time safe: writes the p-dependent entries of `ocp` (the OcpQp given to build()).
  void apply(const VectorCRef& p, qp::OcpQp& ocp) noexcept;
  Index n_entries() const noexcept { return base_.size(); }

 private:
  using Field = std::vector<Vector> qp::OcpQp::*;
  struct Entry {
    Field field = nullptr;  // nullptr: x0
    std::size_t stage = 0;
    Index i = 0;
  };
  std::vector<Entry> entries_;
  Vector base_, values_;
  Matrix map_;
};

}  // namespace trackmpc::mpc::detail
