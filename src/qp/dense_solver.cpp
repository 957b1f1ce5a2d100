#include "trackmpc/qp/dense_solver.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "qp/dense_validation.hpp"
#include "qp/spd_inverse.hpp"
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/timer.hpp"

namespace trackmpc::qp {
namespace {

// A candidate row whose Schur complement c = G_pp − G_pW G_WW⁻¹ G_Wp is below this fraction of
// G_pp is treated as linearly dependent on the working set (GI's "z = 0" case).
constexpr double kDependence = 1e-11;
// A pivot D_kk of H = L D Lᵀ (the sweep's, or L_kk² of the Cholesky factor) below this fraction
// of max |H_ii| means H is not positive definite.
constexpr double kMinPivot = 1e-14;
// A row with no blocking multiplier and a Schur complement below this fraction of G_pp is
// tested as a Farkas ray (near-parallel rows of an infeasible QP), see certify().
constexpr double kNearDependence = 1e-6;
// Violations below this times max(1, |bound|) may be the rounding of the iterate rather than
// of the data: rounding_floor() is computed for them, and a row that depends on the working
// set is added only after the working set's z and y are refined (add_row(), solve()).
constexpr double kSmallViolation = 1e-6;
bool small_violation(double v, double bound) {
  return v <= kSmallViolation * std::max(1.0, std::abs(bound));
}
// accept() refines on the working set when a residual exceeds this fraction of its tolerance.
constexpr double kRefineTrigger = 1e-2;
// Working-set repeats within one solve after which an uncertified cycle is NumericalFailure.
constexpr int kMaxRepeats = 64;
// The largest relative residual ‖Aᵀy‖∞ / Σ|y_i|‖a_i‖₂ of an accepted Farkas certificate.
constexpr double kCertificateResidual = 1e-9;

// The dual Gram matrix G = A H⁻¹ Aᵀ of all m rows is stored when m is at most this; above it
// its entries are formed on demand (gram()) and the constraint values at every dual point
// from z (compute_primal()). Stored, G costs m² doubles and an m_gen²·n product at set-up but
// makes a dual step an m·|W| column update. Measured (docs/performance.md, "Set-up without the
// stored Gram matrix"): stored is 8–15 % faster per step on di_track (m = 20) and di_track_N10
// (m = 48), the two are equal per step from quad_hover (m = 70) on, and on demand set-up is
// faster from quad_hover_N30 (m = 210) on (random_mpc, m = 560: 2.8×).
constexpr Index kStoredGramRows = 128;
// Without a stored G, above this many variables the products with H and H⁻¹ read L() only
// (l_solve(), h_times()); at n = 120 (quad_hover_N30) Eigen's triangular and symmetric kernels
// were slower than h_solve() and the product with H and saved no time when the caches are cold.
constexpr Index kFactorOnlyVariables = 128;

// Set-up products of at most this many multiply-adds run as plain loops (form_gram()).
constexpr Index kLoopProductMultiplyAdds = 4096;

// Up to this many variables w = H⁻¹g is the product with the explicit inverse plus one
// refinement step, above it two substitutions with the Cholesky factor (unconstrained_minimiser).
constexpr Index kProductVariables = 64;

// The set-up's small path (detail::inverse_times_rows(), detail::gram_block_lower()): H⁻¹,
// H⁻¹A_genᵀ and the Gram block A_gen H⁻¹A_genᵀ by kernels on columns padded to a multiple of 8
// rows, summed in accumulators of a length known at compile time. Against the padded sweep
// followed by the loops or Eigen's products of before (interleaved with DAQP's set-up,
// pinned): di_track 1.37 -> 1.22 µs, di_track_N10 3.9 -> 3.7, quad_hover 10.8 -> 9.5. On
// di_track (m_gen²·n = 1000) the Gram block's plain dots stay: the padded kernel, which forms
// whole columns, made its set-up 1.49 µs.
// invert_hessian() takes the small path only without a kept factor, form_gram() tests
// padded_setup() alone: the two agree because the small path's n is below kProductVariables
// (and its m = m_gen + n <= 112 below kStoredGramRows, so G is stored).
static_assert(detail::kPaddedOrder <= kProductVariables &&
                  detail::kPaddedOrder + detail::kPaddedRows <= kStoredGramRows,
              "the small set-up path must imply no kept factor and a stored G");
bool padded_setup(Index n, Index m_gen) {
  return n <= detail::kPaddedOrder && m_gen <= detail::kPaddedRows;
}

enum Side : signed char { kOut = 0, kUpper = 1, kLower = -1, kEq = 2 };

struct Symmetrised {
  double norm = 0.0;           // ‖(H + Hᵀ)/2‖∞ (= its ‖·‖₁, symmetric)
  double diagonal_max = 0.0;   // max |H_ii|
  double symmetric_tol = 0.0;  // check_symmetric()'s, kSymmetryTolerance·max(1, max |H_ij|)
  double asymmetry = 0.0;      // max |H_ij − H_ji|
};

// out = (H + Hᵀ)/2 in one pass over the columns (H finite), with what the set-up needs of it
// and the symmetry test of DenseQp::validate_except_definiteness() (which the constructor
// leaves to this pass, detail::validate_except_definiteness_and_symmetry()).
Symmetrised symmetrise(const Matrix& H, Eigen::Ref<Matrix> out) {
  const Index n = H.rows();
  Symmetrised s;
  double entry_max = 0.0;
  for (Index j = 0; j < n; ++j) {
    const double* __restrict h = H.col(j).data();
    double* __restrict o = out.col(j).data();
    double column_sum = 0.0, column_max = 0.0, column_asym = 0.0;
    for (Index i = 0; i < n; ++i) {
      const double hji = H(j, i);
      const double v = 0.5 * (h[i] + hji);
      o[i] = v;
      column_sum += std::abs(v);
      column_max = std::max(column_max, std::abs(h[i]));
      column_asym = std::max(column_asym, std::abs(h[i] - hji));
    }
    s.norm = std::max(s.norm, column_sum);
    entry_max = std::max(entry_max, column_max);
    s.asymmetry = std::max(s.asymmetry, column_asym);
    s.diagonal_max = std::max(s.diagonal_max, std::abs(o[j]));
  }
  s.symmetric_tol = kSymmetryTolerance * std::max(1.0, entry_max);
  return s;
}

}  // namespace

DenseActiveSetSolver::DenseActiveSetSolver(const DenseQp& qp, const QpSettings& settings)
    : settings_(settings) {
  if (settings.max_iterations < 0) {
    throw InvalidArgument("settings.max_iterations",
                          "expected a positive count or 0 (automatic), got " +
                              std::to_string(settings.max_iterations));
  }
  if (!(settings.time_limit_us >= 0.0)) {
    throw InvalidArgument("settings.time_limit_us", "expected >= 0 (0 = no limit)");
  }
  // Named (the names outgrow std::string's short buffer: two allocations) only on failure.
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(settings.tol_primal)) check_positive(settings.tol_primal, "settings.tol_primal");
  if (!positive(settings.tol_dual)) check_positive(settings.tol_dual, "settings.tol_dual");
  if (qp.nz() == 0) throw InvalidArgument("qp", "expected at least one variable, got nz = 0");
  // validate_except_definiteness() but for H's symmetry, which invert_hessian()'s
  // symmetrisation tests in the pass that reads both triangles anyway (the same named error; on
  // di_track the separate strided pass was 3 % of the set-up). The eigenvalue test of
  // validate() is an O(n³) eigendecomposition; invert_hessian()'s pivots (the sweep's, or the
  // Cholesky factor's above n = 64) prove H positive definite (the stricter condition this
  // solver needs) for less.
  detail::validate_except_definiteness_and_symmetry(qp);

  n_ = qp.nz();
  m_eq_ = qp.n_eq();
  m_c_ = qp.n_ineq();
  m_gen_ = m_eq_ + m_c_;
  m_ = m_gen_ + n_;

  index_storage_.assign(static_cast<std::size_t>(n_ + 1 + 2 * m_gen_), 0);
  gram_stored_ = m_ <= kStoredGramRows;
  factor_only_ = !gram_stored_ && n_ > kFactorOnlyVariables;
  allocate_arena();
  side_.assign(static_cast<std::size_t>(m_), kOut);
  n_w_ = 0;
  solution_.resize(qp);
  certificate_.resize(qp);
  factorize(qp);
  set_up_ = true;
}

// The arena's blocks (dimensions set, gram_stored_ and factor_only_ decided): the per-solve
// vectors (the bounds, w, A w, A z, z, H z, the stationarity residual, the certificate's
// scratch; z and the scratch zeroed), then H, L, A_gen,
// H⁻¹[A_genᵀ I], G, the working set's factorisation and Lᵀ, the absent ones empty; offsets
// rounded up to 8 doubles (64 bytes from the arena's start). The working set's factorisation:
// six (n+1)-vectors (D, f, u, tmp, y0, y; zeroed), G's diagonal (written by factorize()) and
// then its unit lower factor, packed by columns (column k holds L(k, 0..k−1) at offset
// k(k−1)/2, lt_col()): members are at most n, so at most n(n−1)/2 doubles are used; n(n+1)/2
// are allocated, half the (n+1)² square of before. Every factor entry is written when its
// member enters before it is read, so no zero fill: only the leading columns a typical working
// set uses are touched here (the rest of the pages stay untouched until a working set grows
// into them; on quad_hover_N100 the square (n+1)² block was 313 of the set-up's 1266 page
// faults).
void DenseActiveSetSolver::allocate_arena() {
  const bool keep_factor = factor_only_ || n_ > kProductVariables;
  g_order_ = gram_stored_ ? m_ : 0;
  h_order_ = factor_only_ ? 0 : n_;
  l_order_ = keep_factor ? n_ : 0;
  u_order_ = !factor_only_ && n_ > kProductVariables ? n_ : 0;
  Index end = 0;
  auto place = [&end](Index size) {
    const Index offset = end;
    end += (size + 7) / 8 * 8;
    return offset;
  };
  off_bounds_ = place(2 * m_);
  off_w_ = place(n_);
  off_aw_ = place(m_);
  off_cz_ = place(m_);
  off_z_ = place(n_);
  off_hz_ = place(n_);
  off_rd_ = place(n_);
  off_cert_ = place(m_ + n_);
  off_h_ = place(h_order_ * h_order_);
  off_l_ = place(l_order_ * l_order_);
  off_a_ = place(m_gen_ * n_);
  off_mt_ = place(n_ * m_);
  off_g_ = place(g_order_ * g_order_);
  const Index packed = n_ * (n_ + 1) / 2;
  off_ldl_ = place(lt_offset(0) + packed);
  off_u_ = place(u_order_ * u_order_);
  arena_.resize(end);
  z().setZero();
  cert_storage().setZero();
  std::fill_n(arena(off_ldl_), lt_offset(0) + std::min<Index>(packed, 64 * 63 / 2), 0.0);
}

void DenseActiveSetSolver::factorize(const DenseQp& qp) {
  load_rows(qp);
  invert_hessian(qp);
  form_gram();
  factor_valid_ = false;  // the working set is kept, its factorisation is rebuilt
}

// H() (or L()), H⁻¹ (hinv()), on the padded path H⁻¹A_genᵀ too, and the bounds that depend on
// them; throws for an asymmetric or not positive definite H.
void DenseActiveSetSolver::invert_hessian(const DenseQp& qp) {
  // The Cholesky factor is kept (in L()) only where a solve reads it: h_solve() above
  // kProductVariables, l_solve()/h_times() on the factor-only path. Otherwise no factor is
  // formed: H is symmetrised into H() and inverted into H⁻¹'s storage (hinv()) by the symmetric
  // sweep, which at these sizes takes half the time of a Cholesky factorisation and the inverse
  // from it (di_track: 1100 -> 550 cycles; detail::spd_inverse_by_sweep()); on the small path
  // (padded_setup(): n <= 48, m_gen <= 64) with H⁻¹A_genᵀ in the same pass, otherwise on a copy
  // of H in hinv(), H⁻¹A_genᵀ formed by form_gram(). The factor-only
  // path reads H through L() alone (h_times(), the only reader of that triangle), so it keeps no
  // separate copy of H, nor Lᵀ: 2n² fewer doubles to fill at set-up (on quad_hover_N100,
  // 2.6 MB of fresh pages).
  const bool keep_factor = factor_only_ || n_ > kProductVariables;
  Eigen::Ref<Matrix> factor = keep_factor ? Eigen::Ref<Matrix>(L()) : H();
  const Symmetrised sym = symmetrise(qp.H, factor);
  if (!(sym.asymmetry <= sym.symmetric_tol)) {
    // The first check of DenseQp::validate_except_definiteness(): the same named error.
    check_symmetric(qp.H, "H");
    throw InvalidArgument(
        "H", "expected a symmetric matrix, got max |H - H^T| = " + std::to_string(sym.asymmetry));
  }
  h_norm_ = sym.norm;
  const double hmax = sym.diagonal_max;
  if (factor_only_) {
    h_diag_excess_ = factor.diagonal();  // H's until factorised (h_times())
  } else if (keep_factor) {
    H() = factor;
  }
  // The pivots of the sweep are those of H = L D Lᵀ, D_kk = L_kk² of the Cholesky factor.
  bool factorised = false;
  double min_pivot = 0.0;
  if (keep_factor) {
    Eigen::LLT<Eigen::Ref<Matrix>> llt(factor);
    factorised = llt.info() == Eigen::Success;
    if (factorised) min_pivot = factor.diagonal().array().square().minCoeff();
  } else if (padded_setup(n_, m_gen_)) {
    factorised = detail::inverse_times_rows(H(), A_gen(), MT(), min_pivot);  // and H⁻¹A_genᵀ
  } else {
    hinv() = H();
    factorised = detail::spd_inverse_by_sweep(hinv(), ldl_tmp(), min_pivot);
  }
  if (!factorised || !(min_pivot > kMinPivot * hmax)) {
    std::ostringstream os;
    os << "expected a positive definite Hessian (the dense active-set solver needs a strictly "
          "convex QP), but its elimination "
       << (!factorised ? std::string("met a pivot <= 0")
                       : "has a pivot of " + std::to_string(min_pivot))
       << " against max |H_ii| = " << hmax
       << "; add a small regularisation such as H + 1e-8·max|H_ii|·I";
    throw InvalidArgument("H", os.str());
  }
  if (factor_only_) h_diag_excess_ -= L().diagonal();
  // Lᵀ and 1/L_ii for h_solve()'s substitutions, which run above kProductVariables only (U()'s
  // strict lower triangle is never read either).
  if (!factor_only_ && n_ > kProductVariables) {
    U() = L().transpose();
    L_diag_inv_ = L().diagonal().cwiseInverse();
  }
  // With the factor kept: H⁻¹ = L⁻ᵀL⁻¹ from it (dpotri's route, n³/3 multiply-adds;
  // src/qp/spd_inverse.hpp), exactly symmetric.
  if (keep_factor) {
    hinv() = L();
    detail::spd_inverse_from_factor(hinv());
  }
  // w = H⁻¹g by the product with the explicit inverse has a residual ‖g − Hw‖ of order
  // n·eps·κ₁(H)·‖g‖ (Higham, "Accuracy and Stability of Numerical Algorithms", 2nd ed., §14.1;
  // H is symmetric, so ‖H‖₁ = h_norm_). unconstrained_minimiser()'s n ≤ 64 path skips its
  // refinement step (two matrix-vector products per solve) when that bound is below the
  // accept() trigger, 1 % of the relative dual tolerance; the final residual test still
  // guards every answer.
  w_residual_bound_ = static_cast<double>(n_) * std::numeric_limits<double>::epsilon() * h_norm_ *
                      hinv().cwiseAbs().colwise().sum().maxCoeff();
}

// A_gen() and the rows' nonzero column ranges.
void DenseActiveSetSolver::load_rows(const DenseQp& qp) {
  A_gen().topRows(m_eq_) = qp.A_eq;
  A_gen().bottomRows(m_c_) = qp.C;
  // Exploit the zero pattern of condensed constraint rows (a state row of stage k only
  // involves u_0..u_{k-1}): dot products run over the nonzero column range only.
  Index band = 0;
  for (Index i = 0; i < m_gen_; ++i) {
    Index b = 0, e = n_;
    while (b < n_ && A_gen()(i, b) == 0.0) ++b;
    while (e > b && A_gen()(i, e - 1) == 0.0) --e;
    row_begins()[i] = b;
    row_ends()[i] = e;
    band += e - b;
  }
  // Per-row dot products over the band cost ~30 instructions of overhead per row; one dense
  // (row-major, blocked) matrix-vector product has none but touches the zeros. Take the
  // dense product unless the rows are long and sparse enough for the band to pay (about
  // n > mean band + 32, measured with callgrind: di_track_N10 goes dense, quad_hover_N30 and
  // random_mpc stay banded).
  dense_rows_ = m_gen_ > 0 && n_ * m_gen_ < band + 32 * m_gen_;
}

// H⁻¹A_genᵀ (but on the padded path, where invert_hessian() formed it) and G, stored or its
// diagonal.
void DenseActiveSetSolver::form_gram() {
  const bool padded = padded_setup(n_, m_gen_);
  // H⁻¹A_genᵀ as a product with the explicit inverse; triangular solves per column were
  // measured no faster (issue 17, session 8). The per-solve H⁻¹g is made backward stable
  // separately (unconstrained_minimiser). Rows dense enough for the per-step product to be
  // dense (dense_rows_) take one blocked product here too; otherwise it runs over the rows'
  // nonzero column ranges grouped (condensed rows of one stage share theirs), which saves the
  // zeros' multiply-adds at long horizons but costs a small product per group: on di_track
  // (4 groups) and di_track_N10 (6) the one product is 400 -> 250 and 1260 -> 1090 cycles.
  // Up to kLoopProductMultiplyAdds both products run as plain loops (axpys into the columns of
  // H⁻¹A_genᵀ, dots for the lower triangle of the Gram block): at di_track's 1000 multiply-adds
  // each, Eigen's blocked product packs its operands first, and its coefficient-based one
  // (lazyProduct) unrolls into enough code to lose the gain when the set-up's code is cold
  // (interleaved with DAQP's set-up: 1.66 -> 1.80 µs, where the loops give 1.60).
  if (padded) {
    // Formed with H⁻¹ by invert_hessian() (detail::inverse_times_rows()).
  } else if (dense_rows_ && n_ * n_ * m_gen_ <= kLoopProductMultiplyAdds) {
    for (Index j = 0; j < m_gen_; ++j) {
      double* __restrict out = MT().col(j).data();
      for (Index i = 0; i < n_; ++i) out[i] = 0.0;
      const double* a = A_gen().row(j).data();
      for (Index k = 0; k < n_; ++k) {
        const double ak = a[k];
        if (ak == 0.0) continue;
        const double* __restrict h = MT().col(m_gen_ + k).data();  // H⁻¹'s column k
        for (Index i = 0; i < n_; ++i) out[i] += ak * h[i];
      }
    }
  } else if (dense_rows_) {
    MT().leftCols(m_gen_).noalias() = hinv() * A_gen().transpose();
  } else {
    const std::vector<detail::RowGroup> groups =
        detail::band_groups(row_begins(), row_ends(), m_gen_);
    detail::times_banded_transpose(hinv(), A_gen(), groups, MT().leftCols(m_gen_));
  }
  if (gram_stored_) {
    // Every block exactly symmetric: A H⁻¹Aᵀ from its lower triangle (one blocked product,
    // mirrored: up to kStoredGramRows rows it is faster than the banded products by groups,
    // di_track 440 -> 340, di_track_N10 2390 -> 1130, quad_hover 4730 -> 3530 cycles), H⁻¹
    // from the sweep or dpotri's route.
    if (m_gen_ * m_gen_ * n_ <= kLoopProductMultiplyAdds) {
      for (Index j = 0; j < m_gen_; ++j) {
        const double* __restrict mt = MT().col(j).data();
        double* __restrict g = G().col(j).data();
        for (Index i = j; i < m_gen_; ++i) {
          const double* __restrict a = A_gen().row(i).data();
          double acc = 0.0;
          for (Index k = 0; k < n_; ++k) acc += a[k] * mt[k];
          g[i] = acc;
        }
      }
    } else if (padded) {
      detail::gram_block_lower(A_gen(), MT(), G());
    } else {
      G().topLeftCorner(m_gen_, m_gen_).noalias() = A_gen() * MT().leftCols(m_gen_);
    }
    detail::mirror_lower(G().topLeftCorner(m_gen_, m_gen_));
    G().topRightCorner(m_gen_, n_) = MT().leftCols(m_gen_).transpose();
    G().bottomRows(n_) = MT();
    for (Index i = 0; i < m_; ++i) g_diag()[i] = G()(i, i);
  } else {
    // Above kStoredGramRows rows G is not stored: its entries are formed on demand by gram()
    // and only its diagonal is kept (see kStoredGramRows).
    for (Index i = 0; i < m_gen_; ++i) g_diag()[i] = gram(i, i);
    for (Index i = 0; i < n_; ++i) g_diag()[m_gen_ + i] = MT()(i, m_gen_ + i);
  }
}

void DenseActiveSetSolver::update_matrices(const DenseQp& qp) {
  // n_ = 0 only before a set-up (the constructor rejects nz = 0).
  if (n_ == 0) throw InvalidArgument("solver", "update_matrices() called before set-up");
  // Named checks only if one of them fails (the first failing one throws); all before the
  // stored matrices are touched, so a rejected update leaves the solver as it was.
  if (!detail::matrices_plainly_valid(qp, n_, m_eq_, m_c_)) {
    check_shape(qp.H, n_, n_, "H");
    check_shape(qp.A_eq, m_eq_, n_, "A_eq");
    check_shape(qp.C, m_c_, n_, "C");
    check_symmetric(qp.H, "H");  // finite first
    check_finite(qp.A_eq, "A_eq");
    check_finite(qp.C, "C");
  }
  // factorize() overwrites the stored copies of H (H(), L() or H⁻¹'s storage) before it can find
  // that H is not positive definite: the solver is not set up (solve() returns NotSetUp) until
  // an update_matrices() succeeds.
  set_up_ = false;
  factorize(qp);
  set_up_ = true;
}

void DenseActiveSetSolver::set_warm_start(const DenseQpSolution& guess) noexcept {
  if (!set_up_) return;
  for (Index k = 0; k < n_w_; ++k) side_[static_cast<std::size_t>(ws_rows()[k])] = kOut;
  n_w_ = 0;
  factor_valid_ = false;
  if (guess.z.size() != n_ || guess.y_eq.size() != m_eq_ || guess.lam_c.size() != m_c_ ||
      guess.lam_z.size() != n_) {
    return;
  }
  auto take = [&](Index row, double y) {
    if (y == 0.0 || !std::isfinite(y) || n_w_ >= n_) return;
    ws_rows()[n_w_] = row;
    ldl_y()[n_w_] = y;
    side_[static_cast<std::size_t>(row)] = y > 0 ? kUpper : kLower;
    ++n_w_;
  };
  for (Index i = 0; i < m_eq_; ++i) take(i, guess.y_eq(i) == 0.0 ? 1e-300 : guess.y_eq(i));
  for (Index i = 0; i < m_c_; ++i) take(m_eq_ + i, guess.lam_c(i));
  for (Index i = 0; i < n_; ++i) take(m_gen_ + i, guess.lam_z(i));
}

void DenseActiveSetSolver::reset_warm_start() noexcept {
  for (Index k = 0; k < n_w_; ++k) side_[static_cast<std::size_t>(ws_rows()[k])] = kOut;
  n_w_ = 0;
  factor_valid_ = true;
}

// Its side's bound (an equality's lb = ub).
double DenseActiveSetSolver::active_bound(Index row) const noexcept {
  return side_[static_cast<std::size_t>(row)] == kLower ? lb(row) : ub(row);
}

// cz() = A z for every row (z()'s own entries for the bound rows).
void DenseActiveSetSolver::constraint_values() noexcept {
  gen_rows_times(z(), cz());
  cz().tail(n_) = z();
}

// out.head(m_gen_) = A_gen x (the general rows' values; bound rows are x itself).
void DenseActiveSetSolver::gen_rows_times(Eigen::Ref<const Vector> x,
                                          Eigen::Ref<Vector> out) const noexcept {
  if (dense_rows_) {
    out.head(m_gen_).noalias() = A_gen() * x;
    return;
  }
  for (Index i = 0; i < m_gen_; ++i) {
    const Index b = row_begin(i);
    const Index e = row_end(i);
    out(i) = A_gen().row(i).segment(b, e - b).dot(x.segment(b, e - b).transpose());
  }
}

// cz() -= G_{:,W} y_W, four columns at a time so that cz() is loaded and stored once per four
// columns (with G stored, this product is the main per-iteration cost of the cold first solve).
void DenseActiveSetSolver::update_constraint_values() noexcept {
  const Index m = m_;
  double* __restrict values = cz().data();
  Index k = 0;
  for (; k + 4 <= n_w_; k += 4) {
    const double* __restrict c0 = G().col(ws_rows()[k]).data();
    const double* __restrict c1 = G().col(ws_rows()[k + 1]).data();
    const double* __restrict c2 = G().col(ws_rows()[k + 2]).data();
    const double* __restrict c3 = G().col(ws_rows()[k + 3]).data();
    const double y0 = ldl_y()[k], y1 = ldl_y()[k + 1], y2 = ldl_y()[k + 2], y3 = ldl_y()[k + 3];
    for (Index i = 0; i < m; ++i) values[i] -= y0 * c0[i] + y1 * c1[i] + y2 * c2[i] + y3 * c3[i];
  }
  for (; k < n_w_; ++k) {
    const double* __restrict c0 = G().col(ws_rows()[k]).data();
    const double y0 = ldl_y()[k];
    for (Index i = 0; i < m; ++i) values[i] -= y0 * c0[i];
  }
}

// G_ij = a_iᵀH⁻¹a_j, symmetrised as ½(a_iᵀ(H⁻¹a_j) + a_jᵀ(H⁻¹a_i)) (bound rows are identity
// rows, so a bound row's entries are entries of H⁻¹A_genᵀ or H⁻¹): the entries of the Gram
// matrix of all rows that the working-set updates need, on demand — the idea of DAQP, which keeps
// M = A R⁻¹ instead of M Mᵀ (Arnström, Bemporad, Axehill, IEEE TAC 67 (2022) 4362–4369).
// A general pair costs two dot products over the rows' nonzero bands.
double DenseActiveSetSolver::gram(Index i, Index j) const noexcept {
  if (gram_stored_) return G()(i, j);
  if (i >= m_gen_) return MT()(i - m_gen_, j);  // H⁻¹'s block is exactly symmetric (factorize())
  if (j >= m_gen_) return MT()(j - m_gen_, i);
  auto band_dot = [&](Index r, Index c) {
    const Index b = row_begin(r);
    const Index e = row_end(r);
    const double* __restrict a = A_gen().row(r).data();
    const double* __restrict x = MT().col(c).data();
    double s = 0.0;
    for (Index k = b; k < e; ++k) s += a[k] * x[k];
    return s;
  };
  if (i == j) return band_dot(i, i);
  return 0.5 * (band_dot(i, j) + band_dot(j, i));
}

// x <- H⁻¹x with the Cholesky factor H = L Lᵀ: two substitutions, blocked by four columns so
// that x is loaded and stored once per block (the update of the rows below or above a block is
// a 4-column matrix-vector product on contiguous columns of L and of U = Lᵀ). They cost the
// same n² multiply-adds as a product with H⁻¹ but are backward stable: the residual
// ‖H x − b‖ is O(eps·‖H‖‖x‖) instead of O(eps·cond(H)·‖b‖) (see factorize()).
void DenseActiveSetSolver::h_solve(double* __restrict x) const noexcept {
  const Index n = n_;
  const double* __restrict dinv = L_diag_inv_.data();
  const double* __restrict L = arena(off_l_);
  const double* __restrict U = arena(off_u_);
  const Index ld = n;
  // Forward: L y = x.
  Index j0 = 0;
  for (; j0 + 4 <= n; j0 += 4) {
    for (Index j = j0; j < j0 + 4; ++j) {
      const double xj = x[j] * dinv[j];
      x[j] = xj;
      for (Index i = j + 1; i < j0 + 4; ++i) x[i] -= L[i + j * ld] * xj;
    }
    const double x0 = x[j0], x1 = x[j0 + 1], x2 = x[j0 + 2], x3 = x[j0 + 3];
    const double* __restrict c0 = L + j0 * ld;
    const double* __restrict c1 = c0 + ld;
    const double* __restrict c2 = c1 + ld;
    const double* __restrict c3 = c2 + ld;
    for (Index i = j0 + 4; i < n; ++i) x[i] -= c0[i] * x0 + c1[i] * x1 + c2[i] * x2 + c3[i] * x3;
  }
  for (Index j = j0; j < n; ++j) {
    const double xj = x[j] * dinv[j];
    x[j] = xj;
    for (Index i = j + 1; i < n; ++i) x[i] -= L[i + j * ld] * xj;
  }
  // Backward: Lᵀ x = y, i.e. U x = y, blocks of four columns from the last one.
  Index j1 = n;
  for (; j1 >= 4; j1 -= 4) {
    const Index b = j1 - 4;
    for (Index j = j1; j-- > b;) {
      const double xj = x[j] * dinv[j];
      x[j] = xj;
      for (Index i = b; i < j; ++i) x[i] -= U[i + j * ld] * xj;
    }
    const double x0 = x[b], x1 = x[b + 1], x2 = x[b + 2], x3 = x[b + 3];
    const double* __restrict c0 = U + b * ld;
    const double* __restrict c1 = c0 + ld;
    const double* __restrict c2 = c1 + ld;
    const double* __restrict c3 = c2 + ld;
    for (Index i = 0; i < b; ++i) x[i] -= c0[i] * x0 + c1[i] * x1 + c2[i] * x2 + c3[i] * x3;
  }
  for (Index j = j1; j-- > 0;) {
    const double xj = x[j] * dinv[j];
    x[j] = xj;
    for (Index i = 0; i < j; ++i) x[i] -= U[i + j * ld] * xj;
  }
}

// Without a stored G (long horizons) the cold first solve is bound by memory traffic rather
// than flops: its first touch of each n² matrix after other work has evicted the caches
// (performance.md, "Long horizons: the cold solve"). L() holds the Cholesky factor in its lower
// triangle and H's strict upper triangle above it (factorize()), so these two read L() only:
// n² doubles for w, the products with H of the residual check and the refinement, instead of
// L()'s and U()'s halves, H() and H⁻¹ (4n²).
// x <- H⁻¹x = L⁻ᵀ(L⁻¹x): two triangular solves on L()'s lower triangle (the second one by rows
// of Lᵀ, i.e. dot products down L()'s columns), backward stable as h_solve().
void DenseActiveSetSolver::l_solve(Eigen::Ref<Vector> x) const noexcept {
  const auto lower = L().triangularView<Eigen::Lower>();
  lower.solveInPlace(x);
  lower.transpose().solveInPlace(x);
}

// out = H x as the symmetric product over L()'s upper triangle (H's entries off the diagonal,
// L's on it) corrected by (H_ii − L_ii)·x_i.
void DenseActiveSetSolver::h_times(Eigen::Ref<const Vector> x,
                                   Eigen::Ref<Vector> out) const noexcept {
  out.noalias() = L().selfadjointView<Eigen::Upper>() * x;
  out.array() += h_diag_excess_.array() * x.array();
}

// x <- (L D Lᵀ)⁻¹ x over the first n_w_ entries.
void DenseActiveSetSolver::factor_solve(double* x) const noexcept {
  const Index nw = n_w_;
  for (Index k = 1; k < nw; ++k) {
    const double* l = lt_col(k);
    double s = 0.0;
    for (Index j = 0; j < k; ++j) s += l[j] * x[j];
    x[k] -= s;
  }
  for (Index k = 0; k < nw; ++k) x[k] /= ldl_d()[k];
  for (Index i = nw - 1; i > 0; --i) {
    const double* l = lt_col(i);
    const double xi = x[i];
    for (Index j = 0; j < i; ++j) x[j] -= l[j] * xi;
  }
}

// Appends `row` to the working set; f = L⁻¹ G_W,row and c its Schur complement.
bool DenseActiveSetSolver::factor_append(Index row, const double* f, double c) noexcept {
  if (!(c > 0.0) || n_w_ >= n_) return false;
  const Index k = n_w_;
  double* l = lt_col(k);
  for (Index j = 0; j < k; ++j) l[j] = f[j] / ldl_d()[j];
  ldl_d()[k] = c;
  ws_rows()[k] = row;
  ++n_w_;
  return true;
}

// Removes member k: drop row and column k of L D Lᵀ, then the trailing block receives the
// rank-one update D_k l lᵀ (l = column k of L below the diagonal), Gill, Golub, Murray and
// Saunders, Math. Comp. 28 (1974), method C1.
void DenseActiveSetSolver::factor_remove(Index k) noexcept {
  const Index nw = n_w_;
  const Index r = nw - 1 - k;
  double* v = ldl_tmp();
  for (Index i = 0; i < r; ++i) v[i] = lt_col(k + 1 + i)[k];
  double alpha = ldl_d()[k];
  side_[static_cast<std::size_t>(ws_rows()[k])] = kOut;
  for (Index i = k + 1; i < nw; ++i) {
    double* dst = lt_col(i - 1);
    const double* src = lt_col(i);
    for (Index j = 0; j < k; ++j) dst[j] = src[j];
    for (Index j = k + 1; j < i; ++j) dst[j - 1] = src[j];
    ldl_d()[i - 1] = ldl_d()[i];
    ws_rows()[i - 1] = ws_rows()[i];
    ldl_y()[i - 1] = ldl_y()[i];
  }
  n_w_ = nw - 1;
  for (Index j = 0; j < r; ++j) {
    const Index J = k + j;
    const double p = v[j];
    if (p == 0.0) continue;
    const double dj = ldl_d()[J] + alpha * p * p;
    const double beta = p * alpha / dj;
    alpha = ldl_d()[J] * alpha / dj;
    ldl_d()[J] = dj;
    for (Index i = j + 1; i < r; ++i) {
      double& lij = lt_col(k + i)[J];
      v[i] -= p * lij;
      lij += beta * v[i];
    }
  }
}

// Refactorises the candidate working set ws_rows()[0..n_w_) from scratch, dropping rows that
// are linearly dependent on the ones before them.
bool DenseActiveSetSolver::rebuild_working_set() noexcept {
  const Index n_candidates = n_w_;
  n_w_ = 0;
  for (Index k = 0; k < n_candidates; ++k) {
    const Index row = ws_rows()[k];
    const double yk = ldl_y()[k];
    for (Index j = 0; j < n_w_; ++j) ldl_f()[j] = gram(row, ws_rows()[j]);
    for (Index i = 1; i < n_w_; ++i) {
      const double* l = lt_col(i);
      double s = 0.0;
      for (Index j = 0; j < i; ++j) s += l[j] * ldl_f()[j];
      ldl_f()[i] -= s;
    }
    double c = g_diag()[row];
    for (Index j = 0; j < n_w_; ++j) c -= ldl_f()[j] * ldl_f()[j] / ldl_d()[j];
    if (c > kDependence * g_diag()[row] && factor_append(row, ldl_f(), c)) {
      ldl_y()[n_w_ - 1] = yk;
    } else {
      side_[static_cast<std::size_t>(row)] = kOut;
    }
  }
  factor_valid_ = true;
  return true;
}

// a_rowᵀw for one row (the general rows over their nonzero band; bound rows are w itself).
double DenseActiveSetSolver::aw_at(Index row) const noexcept {
  if (aw_full_) return aw()(row);
  if (row >= m_gen_) return w()(row - m_gen_);
  const Index b = row_begin(row);
  const Index e = row_end(row);
  double s = 0.0;
  for (Index j = b; j < e; ++j) s += A_gen()(row, j) * w()(j);
  return s;
}

void DenseActiveSetSolver::ensure_aw() noexcept {
  if (aw_full_) return;
  gen_rows_times(w(), aw());
  aw().tail(n_) = w();
  aw_full_ = true;
}

void DenseActiveSetSolver::compute_multipliers() noexcept {
  for (Index k = 0; k < n_w_; ++k) {
    const Index row = ws_rows()[k];
    const double bound = active_bound(row);
    ldl_y()[k] = -(bound + aw_at(row));
  }
  factor_solve(ldl_y());
}

// Makes the hot-started working set dual feasible. The previous multipliers y⁰ are dual
// feasible for the new data too (the sign conditions do not depend on the vectors), so we walk
// from y⁰ towards the new working-set solution y* and drop the member whose multiplier crosses
// zero first, as in the primal-dual step of DAQP (Arnström et al. 2022, Alg. 1); members that
// start at zero and would turn negative leave at once.
bool DenseActiveSetSolver::fix_dual_signs(int& iterations) noexcept {
  for (Index k = 0; k < n_w_; ++k) {
    const signed char s = side_[static_cast<std::size_t>(ws_rows()[k])];
    ldl_y0()[k] = (s == kEq || s * ldl_y()[k] > 0.0) ? ldl_y()[k] : 0.0;
  }
  compute_multipliers();
  for (;;) {
    Index block = -1;
    double alpha = 1.0;
    for (Index k = 0; k < n_w_; ++k) {
      const signed char s = side_[static_cast<std::size_t>(ws_rows()[k])];
      if (s == kEq) continue;
      const double target = s * ldl_y()[k];
      if (target >= 0.0) continue;
      const double start = s * ldl_y0()[k];
      const double a = start / (start - target);
      if (a < alpha || block < 0) {
        alpha = a;
        block = k;
      }
    }
    if (block < 0) return true;
    for (Index k = 0; k < n_w_; ++k) ldl_y0()[k] += alpha * (ldl_y()[k] - ldl_y0()[k]);
    for (Index k = block; k + 1 < n_w_; ++k) ldl_y0()[k] = ldl_y0()[k + 1];
    factor_remove(block);
    compute_multipliers();
    ++iterations;
  }
}

void DenseActiveSetSolver::compute_primal() noexcept {
  // z = −H⁻¹(g + A_Wᵀ y_W) = −w − Σ_k y_k H⁻¹a_k.
  z() = -w();
  for (Index k = 0; k < n_w_; ++k) {
    const Index row = ws_rows()[k];
    const double yk = ldl_y()[k];
    z().noalias() -= yk * MT().col(row);
  }
  constraint_values();
}

void DenseActiveSetSolver::compute_residuals(const DenseQp& qp) noexcept {
  if (factor_only_) {
    h_times(z(), hz());  // half the memory traffic (l_solve())
  } else {
    hz().noalias() = H() * z();
  }
  rd() = hz() + qp.g;
  // The largest distance |a_kᵀz − b_k| of a working-set row from its bound. A row inside its
  // bound is no violation, but with a multiplier it is a complementarity error |y_k|·|a_kᵀz −
  // b_k|: the point is feasible and stationary, not optimal. On ill-conditioned working sets
  // the primal point from the dual one can leave its rows by 1e-6
  // (DenseRobustness.DuplicatedRowsWithShiftedBounds: 6 of 3000 answers with a complementarity
  // error above 1e-8, the largest 1.4e-6, before accept() tested it).
  double gap = 0.0;
  for (Index k = 0; k < n_w_; ++k) {
    const Index row = ws_rows()[k];
    const double yk = ldl_y()[k];
    const double bound = active_bound(row);
    gap = std::max(gap, std::abs(cz()(row) - bound));
    if (row < m_gen_) {
      const Index b = row_begin(row);
      const Index e = row_end(row);
      rd().segment(b, e - b).noalias() += yk * A_gen().row(row).segment(b, e - b).transpose();
    } else {
      rd()(row - m_gen_) += yk;
    }
  }
  double prim = 0.0, cz_max = 0.0;
  for (Index i = 0; i < m_; ++i) {
    prim = std::max(prim, std::max(lb(i) - cz()(i), cz()(i) - ub(i)));
    cz_max = std::max(cz_max, std::abs(cz()(i)));
  }
  info_.primal_residual = prim;
  working_set_gap_ = gap;
  info_.dual_residual = rd().lpNorm<Eigen::Infinity>();
  // Tolerances are absolute for O(1) data and relative beyond (OSQP's eps_abs + eps_rel·scale
  // with eps_rel = eps_abs): a QP scaled by 1e4 is as solved as the same QP unscaled.
  primal_scale_ = std::max(1.0, cz_max);
  dual_scale_ = std::max({1.0, hz().lpNorm<Eigen::Infinity>(), qp.g.lpNorm<Eigen::Infinity>()});
  info_.objective = 0.5 * z().dot(hz()) + qp.g.dot(z());
}

void DenseActiveSetSolver::write_solution() noexcept {
  solution_.z = z();
  solution_.y_eq.setZero();
  solution_.lam_c.setZero();
  solution_.lam_z.setZero();
  for (Index k = 0; k < n_w_; ++k) {
    const Index row = ws_rows()[k];
    if (row < m_eq_) {
      solution_.y_eq(row) = ldl_y()[k];
    } else if (row < m_gen_) {
      solution_.lam_c(row - m_eq_) = ldl_y()[k];
    } else {
      solution_.lam_z(row - m_gen_) = ldl_y()[k];
    }
  }
}

// The dual ray of GI's infeasibility test: y_p = side, y_W = −side·u with u = G_WW⁻¹G_Wp, for
// which Aᵀy ≈ 0 (c ≈ 0) and the support value Σ y_i·bound_i = −(violation of p) < 0. Written
// into cert() as a candidate for certify().
void DenseActiveSetSolver::write_certificate(Index p, int side, Index n_w) noexcept {
  cert().setZero();
  cert()(p) = side;
  for (Index k = 0; k < n_w; ++k) cert()(ws_rows()[k]) -= side * ldl_u()[k];
}

// The current working-set multipliers as a candidate certificate: on an infeasible QP the dual
// iterates diverge along a Farkas ray, Aᵀy_W = −(Hz + g) stays bounded while y_W grows.
void DenseActiveSetSolver::multipliers_as_certificate() noexcept {
  cert().setZero();
  for (Index k = 0; k < n_w_; ++k) cert()(ws_rows()[k]) = ldl_y()[k];
}

// ray() = Aᵀcert() (general rows over their nonzero band, bound rows as the identity); returns
// Σ |y_i|·‖a_i‖₂, the scale of the sum.
double DenseActiveSetSolver::certificate_ray() noexcept {
  ray() = cert().tail(n_);
  double scale = cert().tail(n_).lpNorm<1>();
  for (Index i = 0; i < m_gen_; ++i) {
    const double yi = cert()(i);
    if (yi == 0.0) continue;
    const Index b = row_begin(i);
    const Index e = row_end(i);
    ray().segment(b, e - b).noalias() += yi * A_gen().row(i).segment(b, e - b).transpose();
    scale += std::abs(yi) * A_gen().row(i).segment(b, e - b).norm();
  }
  return scale;
}

// Farkas' lemma: y with Aᵀy = 0 and support value σ = Σ y_i⁺ub_i − y_i⁻lb_i < 0 proves that no z
// satisfies the rows, since then 0 = yᵀAz ≤ σ + ‖y‖₁·max_i violation_i(z): every z violates
// some row by at least −σ/‖y‖₁. Checks the candidate in cert() after absorbing the residual Aᵀy
// into the variable-bound multipliers where that bound is finite (their rows are the identity,
// so this removes the residual of boxed variables exactly), and accepts it when the residual is
// at rounding level and the proven violation exceeds tol_primal·max(1, |bounds used|) — the
// tolerance of an Optimal answer. Writes certificate_ and the certificate's residual and
// proven violation; false (certificate_ untouched) otherwise.
bool DenseActiveSetSolver::certify() noexcept {
  const double ymax = cert().lpNorm<Eigen::Infinity>();
  if (!(ymax > 0.0) || !std::isfinite(ymax)) return false;
  cert() /= ymax;
  certificate_ray();
  for (Index j = 0; j < n_; ++j) {
    const Index row = m_gen_ + j;
    const double y = cert()(row) - ray()(j);
    if ((y > 0.0 && ub(row) == kInf) || (y < 0.0 && lb(row) == -kInf)) continue;
    cert()(row) = y;
  }
  const double scale = certificate_ray();
  const double residual = ray().lpNorm<Eigen::Infinity>() / std::max(scale, 1e-300);
  double support = 0.0, bound_scale = 1.0;
  for (Index i = 0; i < m_; ++i) {
    const double y = cert()(i);
    if (y == 0.0) continue;
    const double bound = y > 0.0 ? ub(i) : lb(i);
    if (!std::isfinite(bound)) return false;
    support += y * bound;
    bound_scale = std::max(bound_scale, std::abs(bound));
  }
  const double violation = -support / cert().lpNorm<1>();
  if (!(residual <= kCertificateResidual && violation > settings_.tol_primal * bound_scale)) {
    return false;
  }
  certificate_.z.setZero();
  certificate_.y_eq = cert().head(m_eq_);
  certificate_.lam_c = cert().segment(m_eq_, m_c_);
  certificate_.lam_z = cert().tail(n_);
  cert_residual_ = residual;
  cert_violation_ = violation;
  return true;
}

// One step of iterative refinement of the working-set KKT system
//   [H A_Wᵀ; A_W 0][δz; δy] = −[r_d; r_p]  ⇔  G_WW δy = r_p − A_W H⁻¹r_d,  δz = −H⁻¹(r_d + A_Wᵀδy),
// which recovers the digits lost to an ill-conditioned H (needs rd() and cz() up to date).
void DenseActiveSetSolver::refine() noexcept {
  // A correction step: the product with the explicit inverse is accurate enough here and
  // cheaper than the two substitutions.
  // Long horizons without G stored: L() instead of H⁻¹, what the solve has just read (l_solve()).
  if (factor_only_) {
    hz() = rd();
    l_solve(hz());
  } else {
    hz().noalias() = hinv() * rd();  // hz() is scratch here
  }
  for (Index k = 0; k < n_w_; ++k) {
    const Index row = ws_rows()[k];
    const double bound = active_bound(row);
    double a_hr;
    if (row < m_gen_) {
      a_hr = MT().col(row).dot(rd());  // a_rowᵀH⁻¹r_d
    } else {
      a_hr = hz()(row - m_gen_);
    }
    ldl_tmp()[k] = (cz()(row) - bound) - a_hr;
  }
  factor_solve(ldl_tmp());
  z() -= hz();
  for (Index k = 0; k < n_w_; ++k) {
    const Index row = ws_rows()[k];
    const double dy = ldl_tmp()[k];
    ldl_y()[k] += dy;
    z().noalias() -= dy * MT().col(row);
  }
  constraint_values();
}

// Copies the bounds of every row into the bounds block (lb(), ub()) and checks the vectors: false
// for wrong sizes, NaN or infinite g/b_eq, NaN bounds, lb > ub, lb = +inf or ub = −inf.
bool DenseActiveSetSolver::load_data(const DenseQp& qp) noexcept {
  if (qp.g.size() != n_ || qp.b_eq.size() != m_eq_ || qp.c_lb.size() != m_c_ ||
      qp.c_ub.size() != m_c_ || qp.z_lb.size() != n_ || qp.z_ub.size() != n_) {
    return false;
  }
  if (!qp.g.allFinite() || !qp.b_eq.allFinite()) return false;
  // One pass over raw arrays per block (copy and check fused: on di_track the Eigen segment
  // copies and a separate check loop were 8 % of a hot-started solve).
  double* __restrict lb = arena(off_bounds_);
  double* __restrict ub = arena(off_bounds_) + m_;
  bool ok = true;
  auto copy = [&](const double* __restrict lo, const double* __restrict hi, Index offset,
                  Index count) {
    for (Index i = 0; i < count; ++i) {
      const double l = lo[i], u = hi[i];
      lb[offset + i] = l;
      ub[offset + i] = u;
      ok &= (l <= u) & (l != kInf) & (u != -kInf);
    }
  };
  copy(qp.b_eq.data(), qp.b_eq.data(), 0, m_eq_);
  copy(qp.c_lb.data(), qp.c_ub.data(), m_eq_, m_c_);
  copy(qp.z_lb.data(), qp.z_ub.data(), m_gen_, n_);
  return ok;
}

// Unconstrained minimiser w = H⁻¹g and its constraint values; every later quantity is an
// update of these through G (DAQP's least-distance form, see docs/qp.md).
// Two ways to a backward-stable w (residual O(eps·‖H‖‖w‖), which keeps long condensed
// horizons out of refinement): up to n = 64 (kProductVariables) the product with H⁻¹ plus one step
// of refinement on w (three fast matrix-vector products; the step is skipped for a well-conditioned
// H, see w_residual_bound_ in invert_hessian()), above it the two Cholesky substitutions, which
// then cost less (measured on the benchmark QPs, native build).
void DenseActiveSetSolver::unconstrained_minimiser(const DenseQp& qp) noexcept {
  if (n_ <= kProductVariables) {
    w().noalias() = hinv() * qp.g;
    if (w_residual_bound_ > 1e-2 * settings_.tol_dual) {
      rd() = qp.g;  // rd() is scratch until compute_residuals()
      rd().noalias() -= H() * w();
      w().noalias() += hinv() * rd();
    }
  } else {
    w() = qp.g;
    if (factor_only_) {
      l_solve(w());  // L() only (see there)
    } else {
      h_solve(w().data());
    }
  }
  // A w of every row is needed only once the solve takes a dual step with G stored (the
  // constraint values at the dual points); a hot start that is already optimal needs the
  // working set's rows only (compute_multipliers), so the full product is deferred to
  // ensure_aw().
  aw_full_ = false;
}

// Hot start: the working set (and its factorisation) of the previous solve. Adapt the sides
// to the new bounds, drop members whose bound vanished, then make the start dual feasible.
void DenseActiveSetSolver::hot_start(int& iterations) noexcept {
  if (!settings_.warm_start) reset_warm_start();
  if (!factor_valid_) rebuild_working_set();
  for (Index k = n_w_; k-- > 0;) {
    const Index row = ws_rows()[k];
    signed char& s = side_[static_cast<std::size_t>(row)];
    if (lb(row) == ub(row)) {
      s = kEq;
    } else if (s == kEq) {
      s = ldl_y()[k] >= 0.0 ? kUpper : kLower;
    }
    const double bound = s == kLower ? lb(row) : ub(row);
    if (!std::isfinite(bound)) factor_remove(k);
  }
  fix_dual_signs(iterations);
}

// The row outside the working set violated most, by more than `violation` on entry (the
// tolerance); -1 if none. On return `side` is the violated side and `violation` its amount.
// A bound on the rounding error of row p's value at the current dual point: z = −w − Σ_k y_k
// H⁻¹a_k sums terms of size |y_k|·‖H⁻¹a_k‖∞, so its entries carry an error of order
// eps·(‖w‖∞ + Σ_k |y_k|·‖H⁻¹a_k‖∞), and row p's value that times ‖a_p‖₁ (with a safety factor
// of 64). Computed (O(n·|W|)) only for violations below 1e-6·max(1, |violated bound|); 0
// otherwise.
double DenseActiveSetSolver::rounding_floor(Index p) const noexcept {
  const bool upper = cz()(p) - ub(p) >= lb(p) - cz()(p);  // the violated side (finite)
  const double v = upper ? cz()(p) - ub(p) : lb(p) - cz()(p);
  if (!small_violation(v, upper ? ub(p) : lb(p))) return 0.0;
  double spread = w().lpNorm<Eigen::Infinity>();
  for (Index k = 0; k < n_w_; ++k) {
    const Index row = ws_rows()[k];
    const double col = MT().col(row).lpNorm<Eigen::Infinity>();
    spread += std::abs(ldl_y()[k]) * col;
  }
  double a1 = 1.0;
  if (p < m_gen_) {
    const Index b = row_begin(p);
    const Index e = row_end(p);
    a1 = A_gen().row(p).segment(b, e - b).lpNorm<1>();
  }
  return 64.0 * std::numeric_limits<double>::epsilon() * spread * a1;
}

Index DenseActiveSetSolver::most_violated(int& side, double& violation) const noexcept {
  Index p = -1;
  for (Index i = 0; i < m_; ++i) {
    if (side_[static_cast<std::size_t>(i)] != kOut) continue;
    const double vu = cz()(i) - ub(i);
    const double vl = lb(i) - cz()(i);
    if (vu > violation) {
      violation = vu;
      p = i;
      side = kUpper;
    } else if (vl > violation) {
      violation = vl;
      p = i;
      side = kLower;
    }
  }
  return p;
}

// Adds row p, violated by v on side s (GI step 2): raises its multiplier t >= 0 while the
// working set stays active; a partial step drops the member whose multiplier reaches zero
// first. Returns Optimal when p joined the working set, PrimalInfeasible (certificate written)
// when no multiplier blocks a dependent row, NumericalFailure when the factor update fails, and
// Working, with nothing changed, if `refine_first`, p depends on the working set and v is small
// (kSmallViolation): the caller refines z and y on the working set and looks again. A
// dependent row's value is fixed by the working set's, so a small violation of it can be the
// iterate's rounding on an ill-conditioned working set; the pure dual step it would take is
// then as large as that rounding allows (RiccatiIpmCrossCheck case 161, κ(H) = 7.4, 14
// variables: v = 6.7e-9 on a bound row, c = −6.9e-9·G_pp, a step of 1.4e9 that ended in
// NumericalFailure; refined, the row's violation is 0).
Status DenseActiveSetSolver::add_row(Index p, int s, double v, int& iterations,
                                     bool refine_first) noexcept {
  double tp = 0.0;
  const double gpp = g_diag()[p];
  for (bool first_pass = true;; first_pass = false) {
    ++iterations;
    const Index nw = n_w_;
    for (Index j = 0; j < nw; ++j) ldl_f()[j] = gram(p, ws_rows()[j]);
    for (Index i = 1; i < nw; ++i) {
      const double* l = lt_col(i);
      double acc = 0.0;
      for (Index j = 0; j < i; ++j) acc += l[j] * ldl_f()[j];
      ldl_f()[i] -= acc;
    }
    double c = gpp;
    for (Index j = 0; j < nw; ++j) {
      ldl_u()[j] = ldl_f()[j] / ldl_d()[j];
      c -= ldl_f()[j] * ldl_u()[j];
    }
    for (Index i = nw - 1; i > 0; --i) {
      const double* l = lt_col(i);
      const double ui = ldl_u()[i];
      for (Index j = 0; j < i; ++j) ldl_u()[j] -= l[j] * ui;
    }
    // With n independent members any further row is dependent (c = 0 up to rounding). (The
    // violation v is updated with the computed c below even then and may turn negative by
    // rounding; leaving v alone in a pure dual step, or clamping it at 0, is exact arithmetic
    // but derailed the ill-conditioned periodic-MPC QPs of tests/mpc, which this rounding
    // steers to their optimum. A cycle it causes on an infeasible QP is caught below.)
    const bool dependent = !(nw < n_ && c > kDependence * gpp);
    if (dependent && refine_first && first_pass && small_violation(v, s > 0 ? ub(p) : lb(p))) {
      --iterations;
      return Status::Working;
    }
    const double t1 = dependent ? kInf : v / c;
    double t2 = kInf;
    Index block = -1;
    for (Index k = 0; k < nw; ++k) {
      const signed char sk = side_[static_cast<std::size_t>(ws_rows()[k])];
      if (sk == kEq) continue;
      const double du = -s * ldl_u()[k];
      if (sk * du < 0.0) {
        const double ratio = -ldl_y()[k] / du;
        if (ratio < t2) {
          t2 = ratio;
          block = k;
        }
      }
    }
    if (t2 == kInf && (dependent || c < kNearDependence * gpp)) {
      // The ray (y_p = s, y_W = −s·u) is dual feasible; with A_pᵀ ≈ A_Wᵀu it is a Farkas
      // certificate if its support value is negative — checked, not assumed.
      write_certificate(p, s, n_w_);
      if (certify()) return Status::PrimalInfeasible;
      if (dependent) return Status::NumericalFailure;
    }
    const double t = std::min(t1, t2);
    for (Index k = 0; k < nw; ++k) ldl_y()[k] -= t * s * ldl_u()[k];
    tp += t;
    v -= t * c;
    if (t1 <= t2) {
      if (!factor_append(p, ldl_f(), c)) return Status::NumericalFailure;
      ldl_y()[n_w_ - 1] = s * tp;
      side_[static_cast<std::size_t>(p)] =
          lb(p) == ub(p) ? static_cast<signed char>(kEq) : static_cast<signed char>(s);
      return Status::Optimal;
    }
    ldl_y()[block] = 0.0;
    factor_remove(block);
  }
}

// The residuals of the final point, refinement when they exceed 1% of the tolerances — the
// primal one absolute, the dual one relative to dual_scale_ = max(1, ‖Hz‖∞, ‖g‖∞) — and the
// acceptance test of an Optimal status. The dual residual of a well-solved QP sits at its
// rounding floor O(eps·‖H‖‖z‖): against an absolute 1e-11, di_track_N100 (‖H‖ ~ 1e5, condition
// number 1.8e9) refined at every step (2n² more multiply-adds, half of its solve time) for a
// residual it could not lower much. The primal trigger stays absolute: relative to ‖Cz‖∞ it let
// badly scaled random OCPs (Condensing.ExpandedSolutionSatisfiesOcpKkt) end with a
// complementarity error of 1e-6. A second pass only follows a first one that at least halved
// the residual: otherwise the residual is at its rounding floor and another pass costs as much
// as the rest of the solve for nothing; a pass that leaves the answer further from the
// acceptance test is undone. The primal part of the test and of the trigger includes the
// working set's distance from its bounds (working_set_gap_, compute_residuals()).
Status DenseActiveSetSolver::accept(const DenseQp& qp, Status status) noexcept {
  const double tol_p = settings_.tol_primal;
  compute_residuals(qp);
  // The working set's rows must be at their bounds too (working_set_gap_).
  auto residual = [&] {
    return std::max(std::max(info_.primal_residual, working_set_gap_) / tol_p,
                    info_.dual_residual / (settings_.tol_dual * dual_scale_));
  };
  // Long horizons without G stored (factor_only_): no refinement when the stationarity
  // residual is within eps·‖H‖∞‖z‖∞, the rounding of its own computation, and the primal one is
  // below the trigger — a pass cannot lower it (plain quad_hover_N100, condition number 1.3e11:
  // the residual sits there at every step and the pass doubled the median solve time).
  auto at_floor = [&] {
    return factor_only_ && std::max(info_.primal_residual, working_set_gap_) <= 1e-2 * tol_p &&
           info_.dual_residual <=
               std::numeric_limits<double>::epsilon() * h_norm_ * z().lpNorm<Eigen::Infinity>();
  };
  // The acceptance test's measure, relative as documented: accepted if at most 1 (NaN, which
  // every comparison below fails, if a residual is NaN).
  auto acceptance = [&] {
    const double p = std::max(info_.primal_residual, working_set_gap_) / (tol_p * primal_scale_);
    const double d = info_.dual_residual / (settings_.tol_dual * dual_scale_);
    // A NaN in z reaches the objective's sums for sure (a max over residuals may skip it).
    if (std::isnan(p) || std::isnan(d) || !std::isfinite(info_.objective)) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    return std::max(p, d);
  };
  double before = residual();
  for (int pass = 0;
       pass < 2 && status == Status::Optimal && before > kRefineTrigger && !at_floor(); ++pass) {
    // The point before the pass, in the certificate's scratch (free on an Optimal path): a
    // pass on a nearly singular working set can leave the answer further from acceptance (or
    // NaN), and is then undone.
    const double accepted_before = acceptance();
    cert_storage().head(n_) = z();
    for (Index k = 0; k < n_w_; ++k) cert_storage()[n_ + k] = ldl_y()[k];
    refine();
    compute_residuals(qp);
    const double after = residual();
    if (!(acceptance() <= accepted_before)) {
      z() = cert_storage().head(n_);
      for (Index k = 0; k < n_w_; ++k) ldl_y()[k] = cert_storage()[n_ + k];
      constraint_values();
      compute_residuals(qp);
      break;
    }
    if (!(after < 0.5 * before)) break;
    before = after;
  }
  if (status == Status::Optimal && !(acceptance() <= 1.0)) status = Status::NumericalFailure;
  if (status == Status::PrimalInfeasible) {
    info_.primal_residual = cert_violation_;
    info_.dual_residual = cert_residual_;
  }
  return status;
}

// The automatic cap: GI adds every row of the optimal working set at least once and drops some
// on the way, so the count grows with the number of rows. On random strictly convex QPs with a
// known solution (tests/qp/test_dense_robustness.cpp) the count reached 2.2–3.7 times the rows
// m (n = 20..120 variables, n/2..2n general rows, 300 QPs per size); 10·m leaves a margin of
// 2.7, and 200 stays the floor for small problems.
int DenseActiveSetSolver::iteration_cap() const noexcept {
  if (settings_.max_iterations > 0) return settings_.max_iterations;
  constexpr Index kPerRow = 10;
  constexpr Index kFloor = 200;
  constexpr Index kMax = 1 << 30;
  return static_cast<int>(std::min(kMax, std::max(kFloor, kPerRow * m_)));
}

// An order-independent hash of the working set (rows and sides), kept for the last
// kSeen additions; true if the current one was seen among them.
bool DenseActiveSetSolver::working_set_repeats() noexcept {
  std::uint64_t h = 0;
  for (Index k = 0; k < n_w_; ++k) {
    const Index row = ws_rows()[k];
    // splitmix64 finaliser of (row, side): members are summed, so the order does not matter.
    std::uint64_t x = static_cast<std::uint64_t>(row) * 4 +
                      static_cast<std::uint64_t>(side_[static_cast<std::size_t>(row)] + 1);
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    h += x ^ (x >> 31);
  }
  const std::size_t n = std::min<std::size_t>(n_seen_, seen_.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (seen_[i] == h) return true;
  }
  seen_[n_seen_ % seen_.size()] = h;
  ++n_seen_;
  return false;
}

// Exact dual ascent never revisits a working set (the dual objective rises at every addition):
// a repeat is rounding at work. On a degenerate feasible QP it is a detour the next steps leave
// again; on an infeasible QP whose multipliers have outgrown the precision of the constraint
// values it is a cycle, and those multipliers are a certificate. Tests them at each repeat
// (PrimalInfeasible) and gives up after kMaxRepeats uncertified ones (NumericalFailure);
// Optimal: go on. (solve() tracks repeats only beyond n iterations: most hot-started solves end
// before, and the hashing cost them 5 % of their time, di_track in bench/qp_closed_loop.cpp.)
Status DenseActiveSetSolver::on_repeat(int& repeats) noexcept {
  multipliers_as_certificate();
  if (certify()) return Status::PrimalInfeasible;
  return ++repeats > kMaxRepeats ? Status::NumericalFailure : Status::Optimal;
}

Status DenseActiveSetSolver::solve(const DenseQp& qp) noexcept {
  const Stopwatch watch;
  info_.iterations = 0;
  info_.objective = 0.0;
  info_.primal_residual = 0.0;
  info_.dual_residual = 0.0;
  auto finish = [&](Status s) {
    info_.status = s;
    info_.solve_time_us = watch.elapsed_us();
    return s;
  };
  if (!set_up_) return finish(Status::NotSetUp);
  if (!load_data(qp)) return finish(Status::InvalidInput);
  unconstrained_minimiser(qp);
  int it = 0;
  hot_start(it);
  n_seen_ = 0;

  const bool timed = settings_.time_limit_us > 0.0;
  const int cap = iteration_cap();
  int repeats = 0;
  Status status = Status::Optimal;
  bool exact = true;         // this pass uses the explicitly computed primal point
  bool confirmed = false;    // optimality confirmed on the explicit primal point
  bool refined = false;      // z refined on this working set (rounding_floor(), add_row())
  bool refine_next = false;  // refine before the next addition (add_row() returned Working)
  for (;;) {
    if (exact) {
      // z and A z from the dual point (GI's primal step): O(n·|W|) plus the rows' bands. The
      // first pass of every solve, and every pass when G is not stored.
      compute_primal();
    } else {
      // With G stored: the constraint values at the current dual point A z = −A w − G_{:,W} y_W.
      ensure_aw();
      cz() = -aw();
      update_constraint_values();
    }
    int s = 0;
    double v = settings_.tol_primal;
    Index p = most_violated(s, v);
    if (p >= 0 && !refined && (refine_next || v <= rounding_floor(p))) {
      // The violation may be the rounding of z itself (large multipliers on nearly parallel
      // rows, or a row that depends on an ill-conditioned working set): refine z and y on
      // the working set, then look again.
      if (!exact) compute_primal();
      compute_residuals(qp);
      refine();
      refined = exact = true;
      refine_next = false;
      s = 0;
      v = settings_.tol_primal;
      p = most_violated(s, v);
    }
    if (p < 0) {
      if (exact) {
        confirmed = true;
        break;
      }
      exact = true;  // confirm on the explicitly computed primal point
      continue;
    }
    exact = !gram_stored_;
    if (it >= cap) {
      status = Status::MaxIterations;
      break;
    }
    if (timed && watch.elapsed_us() > settings_.time_limit_us) {
      status = Status::TimeLimit;
      break;
    }
    status = add_row(p, s, v, it, !refined);
    refine_next = status == Status::Working;
    if (refine_next) {
      status = Status::Optimal;
      exact = true;  // z from y at the top, then refined
      continue;
    }
    refined = false;
    if (status != Status::Optimal) break;
    if (it > n_ && working_set_repeats()) {
      status = on_repeat(repeats);
      if (status != Status::Optimal) break;
    }
  }
  if (status == Status::MaxIterations || status == Status::TimeLimit) {
    multipliers_as_certificate();
    if (certify()) status = Status::PrimalInfeasible;
  }

  if (!confirmed) compute_primal();
  status = accept(qp, status);
  write_solution();
  info_.iterations = it;
  return finish(status);
}

}  // namespace trackmpc::qp
