#pragma once
// Primal-dual interior-point method (Mehrotra predictor-corrector) on the stage structure of an
// OcpQp. Each Newton step is one Riccati recursion, O(N (nx+nu)^3), with per-stage dimensions.
// Equality rows (g_lb == g_ub, x_lb == x_ub, u_lb == u_ub) are kept as equalities: they enter
// the factorisation through a small dual regularisation and iterative refinement on the exact
// (unregularised) Newton system removes its effect. See docs/qp_ipm.md.
//
// Lifecycle: RiccatiIpm(qp, settings) allocates every workspace (real-time unsafe);
// solve(qp) re-reads all data of qp (same dimensions), never allocates, never throws.
#include <cstdint>
#include <vector>

#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/qp/problem.hpp"

namespace trackmpc {
class Stopwatch;
}  // namespace trackmpc

namespace trackmpc::qp {

/// Algorithm constants of RiccatiIpm (set-up; defaults are the tested ones).
struct RiccatiIpmOptions {
  double reg_primal = 1e-10;        ///< initial primal regularisation ρ added to stage Hessians
  double reg_primal_max = 1e-2;     ///< ρ is raised ×100 after a failed factorisation, up to this
  double reg_equality = 1e-9;       ///< dual regularisation δ of equality rows (penalty 1/δ)
  double reg_equality_min = 1e-13;  ///< δ shrinks (÷10) down to this while ‖r_p‖ stalls
  int max_refinement = 8;           ///< iterative-refinement steps per Newton solve
  double refinement_tol = 1e-13;    ///< relative residual at which refinement stops
  double fraction_to_boundary = 0.995;  ///< τ in α = min(1, τ α_max)
  double infeasibility_tol = 1e-8;      ///< tolerance of the infeasibility certificates (relative)
  double infeasibility_ratio = 1.0;  ///< relaxed certificate: -bᵀd >= ratio·‖Aᵀd‖∞·(1+‖w‖₁)
};

class RiccatiIpm {
 public:
  /// Validates `qp` (qp.validate(), throws InvalidArgument/DimensionError) and allocates every
  /// workspace for its dimensions. The data of `qp` is read again by each solve().
  explicit RiccatiIpm(const OcpQp& qp, const QpSettings& settings = {},
                      const RiccatiIpmOptions& options = {});

  /// Solves the QP held by `qp` (same dimensions as at construction). Real-time safe: never
  /// allocates, never throws. Returns info().status:
  ///  Optimal, PrimalInfeasible, DualInfeasible, MaxIterations, TimeLimit, NumericalFailure,
  ///  InvalidInput (NaN data, NaN/+inf lower or -inf upper bound, lb > ub, changed dimensions).
  /// When the status is not Optimal, solution() holds the last iterate.
  Status solve(const OcpQp& qp) noexcept;

  const OcpQpSolution& solution() const noexcept { return sol_; }
  const QpInfo& info() const noexcept { return info_; }
  /// Settings may be changed between solves (all fields are read by solve()).
  QpSettings& settings() noexcept { return settings_; }
  const QpSettings& settings() const noexcept { return settings_; }
  /// Forget the previous solution: the next solve is a cold start.
  void reset_warm_start() noexcept { have_previous_ = false; }
  /// Use `guess` (dimensions of the set-up problem) as the primal start of the next solve,
  /// unshifted. Returns false (and changes nothing) if a size does not match.
  bool set_primal_guess(const OcpQpSolution& guess) noexcept;

 private:
  enum Kind : std::uint8_t { kNone = 0, kLower = 1, kUpper = 2, kBoth = 3, kEq = 4 };

  struct Stage {
    Index nx = 0, nu = 0, ng = 0, nv = 0, nc = 0, nxn = 0;  // nxn = nx of the next stage
    // Data (copied from the OcpQp at each solve); stage variable w = [u; x].
    Matrix H;                        // nv x nv: [R S; S' Q]
    Vector g;                        // nv: [r; q]
    Matrix BA;                       // nxn x nv: [B A]
    Vector b;                        // nxn
    Matrix Gen;                      // ng x nv: [E D]
    Vector lb, ub;                   // nc: rows [u bounds; x bounds; general]
    std::vector<std::uint8_t> kind;  // nc
    // Iterates.
    Vector w, pi, y;        // y: multipliers of equality rows (nc, zero elsewhere)
    Vector sl, su, ll, lu;  // slacks / multipliers of lower and upper rows (nc)
    // Residuals.
    Vector rd, rp, rgl, rgu, re;  // stationarity, dynamics, lower, upper, equality
    Vector cval;                  // constraint values (nc)
    // Newton system.
    Matrix M;             // nv x nv: regularised stage matrix incl. Bᵀ P B terms
    Matrix P;             // nx x nx cost-to-go Hessian
    Matrix Y;             // nu x nx: L⁻¹ M_ux
    Matrix PBA;           // nxn x nv
    Matrix GW;            // ng x nv scratch
    Vector p, z, tv, mv;  // vector pass
    Vector sig;           // nc: Σ = λ/s of lower+upper rows
    // Right-hand side f and solution v of one linear solve, and refinement buffers.
    Vector fd, fp, fe, vw, vpi, vy, dw, dpi, dy;
    // Full Newton system: right-hand side b and residual e (rows: stationarity, dynamics,
    // equalities, lower/upper slack definitions, lower/upper complementarity).
    Vector b1, b2, b3, b4l, b4u, b5l, b5u, e1, e2, e3, e4l, e4u, e5l, e5u;
    Vector dsl, dsu, dll, dlu;          // step of slacks and multipliers
    Vector dsl_a, dsu_a, dll_a, dlu_a;  // affine (predictor) step
    Vector tmp_nc, tmp_nv;
    /// cval = (w, Gen w): the value of every constraint row at the iterate.
    void eval_constraints() noexcept {
      cval.head(nv) = w;
      cval.tail(ng).noalias() = Gen * w;
    }
    /// The signed multiplier of row j: y_j for an equality, lu_j − ll_j for bounds.
    double signed_multiplier(Index j) const noexcept {
      return signed_sum(kind[static_cast<std::size_t>(j)], y(j), ll(j), lu(j));
    }
    /// `eq` for an equality row, upper − lower for the bounds the row has (also for steps).
    static double signed_sum(std::uint8_t kind, double eq, double lower, double upper) noexcept {
      double v = 0.0;
      if (kind == kEq) v = eq;
      if (kind & kLower) v -= lower;
      if (kind & kUpper) v += upper;
      return v;
    }
  };

  void load(const OcpQp& qp) noexcept;
  bool dims_match(const OcpQp& qp) const noexcept;
  bool classify() noexcept;
  void initial_point() noexcept;
  void residuals(double& res_p, double& res_d, double& mu) noexcept;
  void kkt_residuals(std::size_t k, double& res_p, double& res_d) noexcept;
  bool factorise() noexcept;
  void solve_regularised() noexcept;
  void newton_rhs(bool corrector, double sigma_mu) noexcept;
  void reduce(bool from_e) noexcept;
  void recover(bool from_e, bool add) noexcept;
  double full_residual() noexcept;
  bool solve_newton(bool& finite) noexcept;
  double max_step() const noexcept;
  bool step(double mu, double& sigma_mu, bool& finite) noexcept;
  bool primal_infeasible(bool relaxed) noexcept;
  bool dual_infeasible() noexcept;
  void write_solution(const OcpQp& qp) noexcept;

  // Steps of solve().
  /// State carried between iterations of solve() (stall tests, inaccurate-step count).
  struct IterationState {
    double prev_res_p = 0.0;
    double prev_res_p_stall = 0.0;
    int inaccurate_steps = 0;
  };
  bool load_checked(const OcpQp& qp) noexcept;
  void start_iteration(const OcpQp& qp, IterationState& state) noexcept;
  bool terminated(int it, double res_p, double res_d, double mu, IterationState& state,
                  const Stopwatch& clock, Status& status) noexcept;
  bool newton_direction(double res_p, double mu, IterationState& state, Status& status) noexcept;
  void take_step(const OcpQp& qp) noexcept;
  void store_solution(const OcpQp& qp, Status status) noexcept;

  QpSettings settings_;
  RiccatiIpmOptions opt_;
  std::vector<StageDims> dims_;
  std::vector<Stage> st_;
  Index n_ineq_ = 0;
  double rho_ = 0.0;
  double delta_ = 0.0;            // current dual regularisation δ
  double last_alpha_ = 1.0;       // step length of the last iteration
  double comp_max_ = 0.0;         // max_i s_i λ_i of the current iterate
  double last_refine_res_ = 0.0;  // Newton-system residual after the last refinement
  bool have_previous_ = false;
  bool have_guess_ = false;
  OcpQpSolution sol_;
  OcpQpSolution prev_;
  QpInfo info_;
};

}  // namespace trackmpc::qp
