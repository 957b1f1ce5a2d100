#pragma once
// Scenario files (YAML) parsed and validated into plain structs.
//
// The parsed representation is independent of the controller classes: it says what a file asks
// for (model, constraints, controller settings, estimator, plant, reference, duration) and
// nothing is built here. docs/scenarios.md describes every key, its type and its default.
//
// Every error is a trackmpc::ParseError naming the file, line and column (1-based) and the key
// path (e.g. "controller.Q"), and saying what was expected. Unknown keys are errors.
// All functions here allocate (set-up code), except reference_at(), which is real-time safe.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "trackmpc/core/types.hpp"

namespace trackmpc::io {

/// Where a key sits in its file (1-based line and column; 0 when unknown).
struct SourceLocation {
  int line = 0;
  int column = 0;
};

/// The prediction model x⁺ = A x + B u, y = C x + D u (the seed's (1), with D for generality).
/// A continuous-time model (Ac, Bc) is discretised with a zero-order hold at sample_time; both
/// forms are kept so that `trackmpc check` can report what the file said.
struct ModelSpec {
  Matrix A, B, C, D;         ///< discrete-time model (after discretisation, if continuous)
  double sample_time = 1.0;  ///< s
  bool continuous = false;   ///< true if the file gave Ac, Bc
  Matrix Ac, Bc;             ///< continuous-time model when `continuous`
  Index nx() const { return A.rows(); }
  Index nu() const { return B.cols(); }
  Index ny() const { return C.rows(); }
};

/// A general polytope H v <= h over the state (v = x), the input (v = u) or both (v = (x,u)).
struct PolytopeSpec {
  enum class Over { State, Input, StateInput };
  Over over = Over::StateInput;
  Matrix H;
  Vector h;
};

/// The constraint set Z of the seed's (2): boxes on x and u plus general polytopes.
/// Unbounded components carry ±infinity.
struct ConstraintSpec {
  Vector x_min, x_max;  ///< size nx
  Vector u_min, u_max;  ///< size nu
  std::vector<PolytopeSpec> polytopes;
  /// Z = {(x,u) : H_z (x,u) <= h_z} with the finite box bounds and every polytope stacked
  /// (rows with an infinite bound are left out).
  void as_halfspaces(Matrix& H_z, Vector& h_z) const;
  /// max(0, max_i (H_z (x,u) - h_z)_i): how far (x,u) lies outside Z (0 inside).
  double violation(VectorCRef x, VectorCRef u) const;
};

enum class ControllerKind {
  Target,          ///< steady-state target (5) with the LQR gain around it
  TrackingMpc,     ///< tracking MPC with the target's setpoint (6)
  MpcForTracking,  ///< MPC for tracking with an artificial steady state (8)
};
const char* to_string(ControllerKind kind) noexcept;

enum class TerminalKind {
  InvariantSet,  ///< maximal admissible invariant set (X_f(r) for (6), Γ = O^w_{∞,λ} for (8))
  Equality,      ///< x(N) = x_s (V_f = 0)
};
const char* to_string(TerminalKind kind) noexcept;

/// The offset cost V_O of the MPC for tracking (theory.md A.3).
struct OffsetCostSpec {
  enum class Kind {
    StateQuadratic,   ///< ‖x_s − x_t‖²_T (Limon 2008); T = T_matrix or T_scale·P
    OutputQuadratic,  ///< ‖y_s − r‖²_Qs + ‖u_s‖²_Rs (the entry's ℓ_t)
    OneNorm,          ///< α‖x_s − x_t‖₁ (Ferramosca et al. 2009)
    InfNorm,          ///< α‖x_s − x_t‖_∞
  };
  Kind kind = Kind::StateQuadratic;
  Matrix T;              ///< nx x nx; empty means T_scale · P
  double T_scale = 100;  ///< T = T_scale · P when T is not given
  Matrix Qs, Rs;         ///< OutputQuadratic weights (ny x ny, nu x nu)
  double alpha = 100;    ///< OneNorm / InfNorm weight
};
const char* to_string(OffsetCostSpec::Kind kind) noexcept;

/// Weights of the steady-state target problem (5): ‖C x_s + D u_s − r‖²_Qs + ‖u_s‖²_Rs.
struct TargetSpec {
  Matrix Qs;  ///< ny x ny (default 100·I)
  Matrix Rs;  ///< nu x nu (default I)
};

/// QP solver choice and its main settings.
struct SolverSpec {
  std::string kind = "auto";  ///< a solver name, or "auto" (the library's default)
  int max_iterations = 200;
  double tolerance = 1e-8;  ///< primal/dual residual tolerance
};

struct ControllerSpec {
  ControllerKind kind = ControllerKind::MpcForTracking;
  int N = 10;  ///< prediction horizon (samples)
  Matrix Q;    ///< nx x nx stage weight (default I)
  Matrix R;    ///< nu x nu stage weight (default I)
  TerminalKind terminal = TerminalKind::InvariantSet;
  double lambda = 0.99;  ///< λ ∈ (0,1): steady states in λZ (theory.md A.2)
  OffsetCostSpec offset_cost;
  TargetSpec target;
  SolverSpec solver;
};

/// The disturbance model x⁺ = Ax + Bu + B_d d, y = Cx + C_d d and its steady-state Kalman
/// filter (theory.md D, the seed's (10)).
struct EstimatorSpec {
  bool enabled = false;
  std::string disturbance = "custom";  ///< "input", "output" or "custom" (as the file said)
  Matrix Bd;                           ///< nx x nd
  Matrix Cd;                           ///< ny x nd
  Matrix Qx;     ///< nx x nx process-noise covariance of the state (default 1e-4·I)
  Matrix Qd;     ///< nd x nd covariance of the disturbance random walk (default 1e-2·I)
  Matrix Rv;     ///< ny x ny measurement-noise covariance (default 1e-3·I)
  Vector x0;     ///< initial state estimate (default 0)
  Vector d0;     ///< initial disturbance estimate (default 0)
  Vector d_max;  ///< bound |d_i| <= d_max_i for the MPC controllers' terminal set (required there)
  Index nd() const { return Bd.cols(); }
};

/// The simulated plant: its own model (default: the prediction model), initial state, constant
/// disturbances switched on at `disturbance_start` and Gaussian noise.
struct PlantSpec {
  bool own_model = false;          ///< false: the plant is the prediction model
  ModelSpec model;                 ///< always filled (a copy of the prediction model if !own_model)
  Vector x0;                       ///< initial state (default 0)
  Vector input_disturbance;        ///< size nu, added to u (default 0)
  Vector state_disturbance;        ///< size nx, added to x⁺ (default 0)
  Vector output_disturbance;       ///< size ny, added to y (default 0)
  double disturbance_start = 0.0;  ///< s
  Vector process_noise;            ///< size nx, standard deviations (default 0)
  Vector measurement_noise;        ///< size ny, standard deviations (default 0)
  unsigned seed = 1;               ///< noise generator seed
};

/// A reference schedule r(t) (size ny).
struct ReferenceSpec {
  enum class Kind { PiecewiseConstant, Ramp, Sine, Csv };
  Kind kind = Kind::PiecewiseConstant;
  /// PiecewiseConstant and Csv: r(t) = values[i] for the last times[i] <= t (zero-order hold;
  /// values[0] before times[0]). times strictly increasing.
  std::vector<double> times;
  std::vector<Vector> values;
  Vector initial, slope;     ///< Ramp: r(t) = initial + slope·max(0, t − start)
  double start = 0.0;        ///< Ramp start time, s
  Vector offset, amplitude;  ///< Sine: r(t) = offset + amplitude·sin(2π t/period + phase)
  double period = 1.0;       ///< s
  double phase = 0.0;        ///< rad
  std::string csv_file;      ///< Csv: the file read (absolute path)
};
const char* to_string(ReferenceSpec::Kind kind) noexcept;

/// r(t) into `r` (size ny). Real-time safe: no allocation, no throw.
void reference_at(const ReferenceSpec& reference, double t, VectorRef r) noexcept;

/// Optional `sets:` section, read by `trackmpc sets`.
struct SetsSpec {
  std::vector<Vector> references;  ///< references r for X_f(r) and X_N(r) (default: the
                                   ///< distinct values of a piecewise-constant schedule)
  std::vector<int> horizons;       ///< horizons N for X_N(r) (default: controller N)
};

struct Scenario {
  std::string file;  ///< the path it was read from (or the name given to parse_scenario)
  std::string name;  ///< default: the file's stem
  std::string description;
  ModelSpec model;
  ConstraintSpec constraints;
  ControllerSpec controller;
  EstimatorSpec estimator;
  PlantSpec plant;
  ReferenceSpec reference;
  double duration = 0.0;  ///< s
  SetsSpec sets;
  /// Location of every key read, by key path ("controller.N", "plant.x0", ...).
  std::map<std::string, SourceLocation> locations;

  /// Number of closed-loop samples: round(duration / sample_time).
  Index steps() const;
  /// Location of a key path, or of the closest parent that has one ({0,0} if none).
  SourceLocation locate(const std::string& key_path) const;
};

/// Reads and validates a scenario file. Throws ParseError (file:line:column: key: message),
/// also when the file cannot be opened.
Scenario load_scenario(const std::filesystem::path& path);

/// Parses scenario text; `file` names it in error messages and anchors relative paths (CSV
/// references) at its directory.
Scenario parse_scenario(const std::string& text, const std::string& file = "<string>");

/// A few human-readable lines saying what the scenario would build (dimensions, model, constraints,
/// controller, horizon, solver, estimator, plant, reference, duration): `trackmpc check`.
std::string describe(const Scenario& scenario);

/// A ParseError located at `key_path` of `scenario` with message "key_path: what".
[[noreturn]] void throw_at(const Scenario& scenario, const std::string& key_path,
                           const std::string& what);

}  // namespace trackmpc::io
