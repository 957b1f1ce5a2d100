#pragma once
// Dual active-set solver for strictly convex dense QPs (Goldfarb & Idnani, Math. Prog. 27
// (1983) 1–33), written on the dual Gram matrix G = A H⁻¹ Aᵀ with an LDLᵀ factorisation of the
// working-set block updated as constraints enter and leave (the form used by DAQP: Arnström,
// Bemporad, Axehill, IEEE TAC 67 (2022) 4362–4369). See docs/qp.md for the derivation.
//
//   min ½ zᵀHz + gᵀz  s.t.  A_eq z = b_eq,  c_lb <= C z <= c_ub,  z_lb <= z <= z_ub,   H ≻ 0.
//
// Life cycle: the constructor validates the problem, factorises H and precomputes H⁻¹ and
// H⁻¹Aᵀ (allocates; G only for small problems, otherwise its entries are formed on demand). solve()
// reads only the vectors g, b_eq, c_lb, c_ub, z_lb, z_ub of the problem passed to it (call
// update_matrices() after changing H, A_eq or C), never allocates, never throws and returns a
// Status. Successive solves hot-start from the previous working set and keep its factorisation.
#include <array>
#include <cstdint>
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/qp/problem.hpp"

namespace trackmpc::qp {

class DenseActiveSetSolver {
 public:
  DenseActiveSetSolver() = default;
  /// Validates `qp` and sets the solver up (allocates). Throws InvalidArgument naming "H" if H
  /// is not positive definite (add a small regularisation εI to a semidefinite H), and
  /// InvalidArgument/DimensionError for other invalid data.
  explicit DenseActiveSetSolver(const DenseQp& qp, const QpSettings& settings = {});

  /// Re-reads H, A_eq and C (same dimensions as at set-up) and recomputes the factorisations
  /// (set-up cost, allocates). The working set is kept as a warm start for the next solve.
  /// Throws DimensionError/InvalidArgument for H, A_eq or C as the constructor does; after a
  /// throw for an H that is not positive definite the solver is not set up (solve() returns
  /// NotSetUp) until an update_matrices() succeeds.
  void update_matrices(const DenseQp& qp);

  /// Real-time safe: solves with the vectors of `qp` (g, b_eq, c_lb, c_ub, z_lb, z_ub) and the
  /// matrices given at set-up. Returns Optimal, PrimalInfeasible (certificate() holds a Farkas
  /// ray), MaxIterations, TimeLimit, NumericalFailure, InvalidInput (NaN data, wrong sizes or
  /// lb > ub) or NotSetUp.
  Status solve(const DenseQp& qp) noexcept;

  /// The last solution (z, signed multipliers: > 0 at an upper bound, < 0 at a lower bound).
  const DenseQpSolution& solution() const noexcept { return solution_; }
  const QpInfo& info() const noexcept { return info_; }
  /// After PrimalInfeasible: y = (y_eq, lam_c, lam_z), normalised to ‖y‖∞ = 1, with
  /// A_eqᵀy_eq + Cᵀlam_c + lam_z = 0 and Σ y_i⁺·ub_i − y_i⁻·lb_i < 0 (a Farkas certificate: no z
  /// can satisfy the constraints). z is zero.
  const DenseQpSolution& certificate() const noexcept { return certificate_; }

  /// Real-time safe: the next solve starts from the working set given by the nonzero
  /// multipliers of `guess` (its sign selects the bound); the factorisation is rebuilt.
  void set_warm_start(const DenseQpSolution& guess) noexcept;
  /// Real-time safe: the next solve starts from the empty working set.
  void reset_warm_start() noexcept;

  QpSettings& settings() noexcept { return settings_; }
  const QpSettings& settings() const noexcept { return settings_; }
  Index nz() const noexcept { return n_; }
  /// The iteration cap in force: settings().max_iterations, or if that is 0 the automatic
  /// max(200, 10·(n_eq + n_ineq + nz)).
  int iteration_cap() const noexcept;
  /// Number of constraints in the current working set.
  Index working_set_size() const noexcept { return n_w_; }

 private:
  void allocate_arena();              // arena_'s blocks, by the dimensions
  void factorize(const DenseQp& qp);  // load_rows(), invert_hessian(), form_gram()
  void invert_hessian(const DenseQp& qp);
  void load_rows(const DenseQp& qp);  // A_gen() and its rows' nonzero column ranges
  void form_gram();
  // Steps of solve().
  bool load_data(const DenseQp& qp) noexcept;                // lb(), ub() of all rows, checks
  void unconstrained_minimiser(const DenseQp& qp) noexcept;  // w = H⁻¹g, A w
  void hot_start(int& iterations) noexcept;                  // previous working set, dual feasible
  Index most_violated(int& side, double& violation) const noexcept;
  double rounding_floor(Index row) const noexcept;  // rounding bound of row's value (z's sum)
  Status add_row(Index p, int side, double violation, int& iterations,
                 bool refine_first) noexcept;                // GI step 2
  Status accept(const DenseQp& qp, Status status) noexcept;  // residuals, refinement, test
  void h_solve(double* x) const noexcept;  // x <- H⁻¹x with the Cholesky factor L()
  // G not stored (long horizons): products with H and H⁻¹ that read L() only, see the source.
  void l_solve(Eigen::Ref<Vector> x) const noexcept;  // x <- H⁻¹x from L()'s lower triangle
  void h_times(Eigen::Ref<const Vector> x,
               Eigen::Ref<Vector> out) const noexcept;  // out = H x from L()'s upper one
  double gram(Index i, Index j) const noexcept;         // G_ij = a_iᵀH⁻¹a_j (all rows)
  void update_constraint_values() noexcept;             // cz() -= G_{:,W} y_W (G stored)
  void gen_rows_times(Eigen::Ref<const Vector> x,
                      Eigen::Ref<Vector> out) const noexcept;  // out.head(m_gen_) = A_gen x
  void constraint_values() noexcept;                           // cz() = A z() (all rows)
  // Working-set factorisation G_WW = L D Lᵀ.
  void factor_solve(double* x) const noexcept;  // x <- G_WW⁻¹ x
  bool factor_append(Index row, const double* f, double c) noexcept;
  void factor_remove(Index k) noexcept;
  bool rebuild_working_set() noexcept;     // append ws_rows() one by one (drops dependent rows)
  void compute_multipliers() noexcept;     // y_W = -G_WW⁻¹(bound_W + (Aw)_W)
  double aw_at(Index row) const noexcept;  // (A w)_row, from aw() once it is full
  void ensure_aw() noexcept;               // aw() = A w for every row
  bool fix_dual_signs(int& iterations) noexcept;
  void compute_primal() noexcept;  // z from w and y_W
  void compute_residuals(const DenseQp& qp) noexcept;
  void refine() noexcept;
  void write_solution() noexcept;
  void write_certificate(Index p, int side, Index n_w) noexcept;  // GI's ray -> cert()
  void multipliers_as_certificate() noexcept;                     // y_W -> cert()
  double certificate_ray() noexcept;                              // ray() = Aᵀcert()
  bool certify() noexcept;  // checks cert(), writes certificate_ if it proves infeasibility
  bool working_set_repeats() noexcept;
  Status on_repeat(int& repeats) noexcept;  // a repeated working set: certify or count

  QpSettings settings_;
  QpInfo info_;
  DenseQpSolution solution_;
  DenseQpSolution certificate_;
  bool set_up_ = false;

  Index n_ = 0;      // variables
  Index m_eq_ = 0;   // equality rows (first)
  Index m_c_ = 0;    // general inequality rows
  Index m_gen_ = 0;  // m_eq_ + m_c_
  Index m_ = 0;      // all rows: general rows then one row per variable bound

  // The set-up's matrices, the working set's factor and the per-solve vectors in one allocation
  // (arena_, each block at an offset of a multiple of 64 bytes from its start, which is aligned
  // as Eigen aligns a Vector, to EIGEN_MAX_ALIGN_BYTES: 16 bytes in a portable build, 64 with
  // AVX-512). The matrices' Maps assume no alignment, the vectors' (VectorMap) that one, which
  // their blocks' starts have: with unaligned Maps the per-step solve was 3–6 % slower on
  // di_track and quad_hover than with the separate Vectors of before. One block rather than
  // fourteen: freed, a block of this size raises glibc's dynamic mmap and trim thresholds, so
  // the next set-up of a solver of the same size reuses its pages instead of faulting fresh
  // ones in, and a set-up makes 9 allocations instead of 17 (docs/qp.md, "Repeated set-ups and
  // the allocator").
  Vector arena_;
  static_assert(EIGEN_MAX_ALIGN_BYTES <= 64, "the arena's blocks start at multiples of 64 bytes");
  using VectorMap = Eigen::Map<Vector, Eigen::AlignedMax>;  // a vector block of the arena
  using ConstVectorMap = Eigen::Map<const Vector, Eigen::AlignedMax>;
  Index off_a_ = 0, off_mt_ = 0, off_g_ = 0, off_h_ = 0, off_l_ = 0, off_u_ = 0, off_ldl_ = 0;
  Index g_order_ = 0, h_order_ = 0, l_order_ = 0, u_order_ = 0;  // 0: the block is absent
  double* arena(Index offset) noexcept { return arena_.data() + offset; }
  const double* arena(Index offset) const noexcept { return arena_.data() + offset; }
  // H, symmetrised (absent on the factor-only path: L() holds it, see factorize()).
  Eigen::Map<Matrix> H() noexcept { return {arena(off_h_), h_order_, h_order_}; }
  Eigen::Map<const Matrix> H() const noexcept { return {arena(off_h_), h_order_, h_order_}; }
  // Cholesky factor of H = L Lᵀ, lower triangle (64 < n or factor-only; else absent).
  Eigen::Map<Matrix> L() noexcept { return {arena(off_l_), l_order_, l_order_}; }
  Eigen::Map<const Matrix> L() const noexcept { return {arena(off_l_), l_order_, l_order_}; }
  // Lᵀ for h_solve()'s back substitution (64 < n, not factor-only; else absent).
  Eigen::Map<Matrix> U() noexcept { return {arena(off_u_), u_order_, u_order_}; }
  Eigen::Map<const Matrix> U() const noexcept { return {arena(off_u_), u_order_, u_order_}; }
  Vector L_diag_inv_;              // 1 / L_ii (h_solve(): 64 < n, not factor-only)
  double w_residual_bound_ = 1.0;  // relative residual bound of w = H⁻¹g by the inverse
  Vector h_diag_excess_;  // H_ii − L_ii (factor-only: h_times() takes H's off-diagonal from L())
  double h_norm_ = 0.0;   // ‖H‖∞ (accept(): the rounding floor of the stationarity residual)
  // General rows [A_eq; C], row-major.
  Eigen::Map<RowMatrix> A_gen() noexcept { return {arena(off_a_), m_gen_, n_}; }
  Eigen::Map<const RowMatrix> A_gen() const noexcept { return {arena(off_a_), m_gen_, n_}; }
  // Index storage, one allocation: the working set's rows (ws_rows(), n+1 slots), then the
  // nonzero column range [row_begin(i), row_end(i)) of each general row.
  std::vector<Index> index_storage_;
  Index* ws_rows() noexcept { return index_storage_.data(); }
  const Index* ws_rows() const noexcept { return index_storage_.data(); }
  Index* row_begins() noexcept { return index_storage_.data() + (n_ + 1); }
  Index* row_ends() noexcept { return index_storage_.data() + (n_ + 1 + m_gen_); }
  Index row_begin(Index i) const noexcept { return index_storage_[std::size_t(n_ + 1 + i)]; }
  Index row_end(Index i) const noexcept { return index_storage_[std::size_t(n_ + 1 + m_gen_ + i)]; }
  bool dense_rows_ = false;  // A_gen x as one dense product rather than per-row band dots
  // H⁻¹Aᵀ over all m rows, n x m: H⁻¹A_genᵀ, then H⁻¹ itself (the bound rows' identity), so
  // that a row's column is one contiguous column for every kind of row.
  Eigen::Map<Matrix> MT() noexcept { return {arena(off_mt_), n_, m_}; }
  Eigen::Map<const Matrix> MT() const noexcept { return {arena(off_mt_), n_, m_}; }
  Eigen::Map<Matrix> hinv() noexcept { return {arena(off_mt_) + n_ * m_gen_, n_, n_}; }
  Eigen::Map<const Matrix> hinv() const noexcept { return {arena(off_mt_) + n_ * m_gen_, n_, n_}; }
  // The dual Gram matrix A H⁻¹ Aᵀ over all m rows (bounds = identity rows), stored only for
  // small m (gram_stored_, see kStoredGramRows in the source); its diagonal always.
  bool gram_stored_ = false;
  Eigen::Map<Matrix> G() noexcept { return {arena(off_g_), g_order_, g_order_}; }
  Eigen::Map<const Matrix> G() const noexcept { return {arena(off_g_), g_order_, g_order_}; }
  bool factor_only_ = false;  // G not stored and n large: l_solve()/h_times() (see the source)

  // Per-solve data, in the arena's first blocks (allocate_arena()).
  Index off_bounds_ = 0, off_w_ = 0, off_aw_ = 0, off_cz_ = 0, off_z_ = 0, off_hz_ = 0;
  Index off_rd_ = 0, off_cert_ = 0;
  // The bounds of all rows, lower then upper.
  double lb(Index row) const noexcept { return arena(off_bounds_)[row]; }
  double ub(Index row) const noexcept { return arena(off_bounds_)[m_ + row]; }
  double active_bound(Index row) const noexcept;          // the bound a working-set row is held at
  VectorMap w() noexcept { return {arena(off_w_), n_}; }  // H⁻¹ g
  ConstVectorMap w() const noexcept { return {arena(off_w_), n_}; }
  // A w (all rows), computed when first needed (aw_full_).
  VectorMap aw() noexcept { return {arena(off_aw_), m_}; }
  ConstVectorMap aw() const noexcept { return {arena(off_aw_), m_}; }
  bool aw_full_ = false;
  // Constraint values A z (all rows).
  VectorMap cz() noexcept { return {arena(off_cz_), m_}; }
  ConstVectorMap cz() const noexcept { return {arena(off_cz_), m_}; }
  // The primal point z, H z and the stationarity residual H z + g + Aᵀy.
  VectorMap z() noexcept { return {arena(off_z_), n_}; }
  ConstVectorMap z() const noexcept { return {arena(off_z_), n_}; }
  VectorMap hz() noexcept { return {arena(off_hz_), n_}; }
  ConstVectorMap hz() const noexcept { return {arena(off_hz_), n_}; }
  VectorMap rd() noexcept { return {arena(off_rd_), n_}; }
  ConstVectorMap rd() const noexcept { return {arena(off_rd_), n_}; }
  double primal_scale_ = 1.0, dual_scale_ = 1.0;  // of the acceptance test
  double working_set_gap_ = 0.0;  // max |a_kᵀz − b_k| over the working set (compute_residuals)

  // Working set: ws_rows()[k] is the row of member k, side_[row] in {0, +1 upper, -1 lower,
  // 2 equality}; ldl_y()[k] its signed multiplier. Factor G_WW = L D Lᵀ: unit lower L and D.
  std::vector<signed char> side_;
  Index n_w_ = 0;
  // The working-set factor's storage, one allocation (scalar access only, no Eigen views):
  // six (n+1)-vectors (D of the factor, the candidate row's Gram column f, the multiplier step
  // u, a scratch vector, the multipliers y0 at the start of a dual step, the working set's
  // multipliers y), the m diagonal entries of the Gram matrix G, then L packed by columns:
  // lt_col(k)[j] = L(k, j) for j < k (row k of L). L, D and y persist between solves (the hot
  // start).
  double* ldl_d() noexcept { return arena(off_ldl_); }
  const double* ldl_d() const noexcept { return arena(off_ldl_); }
  double* ldl_f() noexcept { return arena(off_ldl_) + (n_ + 1); }
  double* ldl_u() noexcept { return arena(off_ldl_) + 2 * (n_ + 1); }
  double* ldl_tmp() noexcept { return arena(off_ldl_) + 3 * (n_ + 1); }
  double* ldl_y0() noexcept { return arena(off_ldl_) + 4 * (n_ + 1); }
  double* ldl_y() noexcept { return arena(off_ldl_) + 5 * (n_ + 1); }
  const double* ldl_y() const noexcept { return arena(off_ldl_) + 5 * (n_ + 1); }
  double* g_diag() noexcept { return arena(off_ldl_) + 6 * (n_ + 1); }
  const double* g_diag() const noexcept { return arena(off_ldl_) + 6 * (n_ + 1); }
  double* lt_col(Index k) noexcept { return arena(off_ldl_ + lt_offset(k)); }
  const double* lt_col(Index k) const noexcept { return arena(off_ldl_ + lt_offset(k)); }
  Index lt_offset(Index k) const noexcept { return 6 * (n_ + 1) + m_ + k * (k - 1) / 2; }
  bool factor_valid_ = false;  // the factor matches ws_rows()[0..n_w_)

  // Infeasibility: a candidate certificate (one signed entry per row) and Aᵀ of it, in one
  // allocation (cert(), ray()), and the accepted certificate's relative residual and proven
  // least violation.
  Eigen::Map<Vector> cert_storage() noexcept { return {arena(off_cert_), m_ + n_}; }
  Eigen::Map<Vector> cert() noexcept { return {arena(off_cert_), m_}; }
  Eigen::Map<Vector> ray() noexcept { return {arena(off_cert_) + m_, n_}; }
  double cert_residual_ = 0.0, cert_violation_ = 0.0;
  // Hashes of the working sets after the last additions of this solve (cycle detection).
  std::array<std::uint64_t, 16> seen_{};
  std::size_t n_seen_ = 0;
};

}  // namespace trackmpc::qp
