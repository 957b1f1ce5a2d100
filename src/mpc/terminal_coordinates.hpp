#pragma once
// Private: terminal-state coordinates of a condensed QP (docs/mpc.md "Terminal-state
// coordinates"). The plain condensed QP has z = (u_0, ..., u_{N−1}) and its terminal rows
// (Γ of the MPC for tracking: most of the rows) act on x_N = x̄_N + Γ_N z, i.e. on every column.
// Replacing n_N = dim x_N of the inputs z_π, chosen by pivoted QR on the columns of Γ_N
// (Businger & Golub 1965: the largest remaining column at each step, so that Γ_π is well
// conditioned and ‖Γ_π⁻¹Γ_ρ‖ small; for the MPC for tracking the earliest inputs and θ), by the
// scaled terminal state ξ = S⁻¹x_N,
//
//   z_π = Γ_π⁻¹ (S ξ − x̄_N − Γ_ρ z_ρ),   z = T z' + t(p),   z' = (z_ρ, ξ),
//   t_π = −Γ_π⁻¹ x̄_N,  t_ρ = 0,   S_jj = 1/‖Γ_π⁻¹ e_j‖ (unit columns of Γ_π⁻¹S),
//
// is an affine change of variables: the same QP, min ½z'ᵀ(TᵀHT)z' + (Tᵀ(g + Ht))ᵀz' with rows
// C T z' ∈ [c_lb − Ct, c_ub − Ct] and the bounds of z_π as general rows, whose terminal rows
// have a band of n_N columns (the dense solver evaluates general rows by their nonzero column
// band). x̄_N is affine in the sample's parameter p, so are t(p) and the transformed vectors:
// their maps are read off the Condenser at set-up as ParametricUpdate does.
#include <functional>
#include <map>
#include <vector>

#include "mpc/parametric.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/qp/condensing.hpp"
#include "trackmpc/qp/problem.hpp"

namespace trackmpc::mpc::detail {

/// out += M p for a map M whose rows depend on few of p's entries, each on its own: rows with
/// the same nonzero columns form a group, multiplied on those columns only (the bounds of the
/// terminal rows depend on d̂ alone, most rows' lower bounds on nothing). Entries below 1e-13
/// of their row's largest are dropped at set-up (the rounding left where the change of
/// variables cancels x0 out of a terminal row's bound exactly).
class RowGroupedMap {
 public:
  /// Set-up (allocates).
  void build(const Matrix& full);
  /// Real-time safe.
  void add_to(const VectorCRef& p, VectorRef out) const noexcept;

 private:
  struct Group {
    std::vector<Index> rows, cols;
    Matrix M;
    mutable Vector gathered, product;  // workspaces of add_to
  };
  std::vector<Group> groups_;
};

class TerminalCoordinates {
 public:
  /// Set-up (allocates): the change of variables for the plain condensation `condenser` of `ocp`
  /// (`dense` its DenseQp) and the maps p → the transformed QP's vectors, by probing
  /// `fill(p)` + Condenser::update as ParametricUpdate::build (leaves the data of p = 0).
  /// Returns false — and is then unusable — when Γ_N has no n_N independent columns (a column
  /// is independent when more than 1e-6 of its norm remains), the QP has at most n_N variables
  /// (nothing would remain of the inputs), or it has equalities.
  bool build(qp::OcpQp& ocp, qp::Condenser& condenser, qp::DenseQp& dense, Index n_p,
             const std::function<void(const Vector&)>& fill);
  /// The transformed QP (its vectors as of the last apply()).
  qp::DenseQp& qp() noexcept { return qp_; }
  const qp::DenseQp& qp() const noexcept { return qp_; }
  /// Variables kept from the plain QP (the others, n_N of them, are replaced by ξ).
  Index n_kept() const noexcept { return static_cast<Index>(rest_.size()); }
  /// Real-time safe: the transformed QP's vectors (g, c_lb, c_ub) for parameter p.
  void apply(const VectorCRef& p) noexcept;
  /// Real-time safe: z = T z' + t(p) of the p of the last apply() (z of the plain QP's size).
  void recover(const VectorCRef& z_new, VectorRef z) const noexcept;
  /// Σ over the rows of C of the width of their nonzero column band: the cost of one product
  /// C·z by bands.
  static Index band_width_sum(const Matrix& C);

 private:
  bool choose_pivots(const Matrix& gamma_N);
  void transform_matrices(const qp::DenseQp& dense, const Matrix& gamma_N);
  // The transformed vectors of the current plain `dense` and x̄_N (set-up; allocates).
  void transform_vectors(const qp::DenseQp& dense, const Vector& xbar_N, Vector& g, Vector& lb,
                         Vector& ub, Vector& t) const;

  std::vector<Index> piv_, rest_;   // columns of z replaced by ξ, kept (in order)
  std::vector<Index> bounded_piv_;  // indices into piv_ of z_π entries with a finite bound
  Matrix T_piv_;                    // n_N x nz': z_π = T_piv z' + t_π
  Matrix Gp_inv_;                   // Γ_π⁻¹
  Matrix T_;                        // nz x nz' (set-up)
  qp::DenseQp qp_;
  Vector g0_, lb0_, ub0_, t0_, t_;
  CompactMap Gg_, Gt_;
  RowGroupedMap Gl_, Gu_;
};

}  // namespace trackmpc::mpc::detail
