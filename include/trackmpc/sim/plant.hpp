#pragma once
// Simulated plants for closed-loop tests and demos: a linear plant with its own matrices,
// unmeasured disturbances and measurement noise, and the nonlinear CSTR of Pannocchia &
// Rawlings (2003). Simulation code: it may allocate and it throws on misuse.
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "trackmpc/core/types.hpp"
#include "trackmpc/model/linear_model.hpp"

namespace trackmpc::sim {

/// A plant simulated one sample at a time. output() is the measurement at the current state,
/// including the noise drawn for this sample (so repeated calls agree until the next step()).
class Plant {
 public:
  virtual ~Plant() = default;
  virtual Index nx() const = 0;
  virtual Index nu() const = 0;
  virtual Index ny() const = 0;
  virtual Vector state() const = 0;        ///< the true state x(k)
  virtual Vector output() const = 0;       ///< the measured y(k)
  virtual void step(const Vector& u) = 0;  ///< apply u(k) for one sample: x(k) -> x(k+1)
  virtual Index sample() const = 0;        ///< k, the number of steps taken
  /// state() and output() into preallocated storage (sizes nx, ny); the defaults copy, plants
  /// that can do so override them without allocating (sim::ClosedLoop uses these).
  virtual void state_into(VectorRef x) const { x = state(); }
  virtual void output_into(VectorRef y) const { y = output(); }
};

/// An unmeasured disturbance signal w(k) (size nw):
///   w(k) = 0 for k < start,   w(k) = value + slope·(k − start) for k ≥ start.
struct DisturbanceSignal {
  Vector value;     ///< level from sample `start` on
  Vector slope;     ///< drift per sample from `start` on (empty: 0)
  Index start = 0;  ///< first sample at which the signal acts

  static DisturbanceSignal constant(Vector value);                      ///< from k = 0
  static DisturbanceSignal step(Vector value, Index start);             ///< a step at k = start
  static DisturbanceSignal ramp(Vector slope_per_sample, Index start);  ///< slow drift
  Index size() const { return value.size(); }
  Vector at(Index k) const;
  /// at(k) into w (size(); no allocation).
  void at_into(Index k, VectorRef w) const noexcept;
};

/// x(k+1) = A x + B u + Σ_i Bw_i w_i(k),   y(k) = C x + D u_held + Σ_i Dw_i w_i(k) + v(k),
/// with the plant's own (A, B, C, D) (which may differ from any controller's model),
/// u_held the input currently applied (the last step()'s u, initially 0) and v(k) Gaussian
/// white noise with the given standard deviations drawn from std::mt19937_64(seed).
class LtiPlant : public Plant {
 public:
  /// x0 empty means 0. Throws DimensionError for a wrong-sized x0.
  explicit LtiPlant(model::LinearModel model, Vector x0 = Vector());

  /// Adds a disturbance entering the state through Bw (n x nw) and the output through Dw
  /// (p x nw; empty = 0). Throws DimensionError / InvalidArgument for inconsistent sizes.
  void add_disturbance(DisturbanceSignal signal, Matrix Bw, Matrix Dw = Matrix());
  /// Gaussian measurement noise with per-output standard deviations (size p, >= 0).
  void set_measurement_noise(Vector stddev, std::uint64_t seed);
  /// Gaussian process noise w(k) added to x(k+1), per-state standard deviations (size n, >= 0),
  /// drawn from its own std::mt19937_64(seed).
  void set_process_noise(Vector stddev, std::uint64_t seed);
  /// Sets the state and restarts the sample counter at 0.
  void reset(Vector x0);

  Index nx() const override { return model_.n(); }
  Index nu() const override { return model_.m(); }
  Index ny() const override { return model_.p(); }
  Vector state() const override { return x_; }
  Vector output() const override;
  /// Allocates nothing (the buffers are sized by the constructor and add_disturbance).
  void step(const Vector& u) override;
  Index sample() const override { return k_; }
  void state_into(VectorRef x) const override { x = x_; }
  void output_into(VectorRef y) const override;
  const model::LinearModel& model() const { return model_; }

 private:
  struct Channel {
    DisturbanceSignal signal;
    Matrix Bw, Dw;
    mutable Vector w;  ///< workspace of size nw
  };
  void draw_noise();
  model::LinearModel model_;
  Vector x_, u_held_, noise_, noise_std_, process_std_, xn_;
  std::vector<Channel> channels_;
  std::mt19937_64 rng_, process_rng_;
  Index k_ = 0;
};

/// Parameters of the CSTR of Pannocchia & Rawlings (AIChE J. 49(2), 2003, example 1; also
/// Rawlings, Mayne & Diehl, "Model Predictive Control", 2nd ed. 2017, Example 1.11):
/// an exothermic first-order reaction A -> B in a cylindrical tank with a cooling jacket.
/// Time unit: minute.
struct CstrParameters {
  double F0 = 0.1;         ///< nominal inlet flow, m³/min (the unmeasured disturbance)
  double T0 = 350.0;       ///< inlet temperature, K
  double c0 = 1.0;         ///< inlet concentration of A, kmol/m³
  double r = 0.219;        ///< tank radius, m
  double k0 = 7.2e10;      ///< pre-exponential factor, 1/min
  double E_over_R = 8750;  ///< activation temperature E/R, K
  double U = 54.94;        ///< heat transfer coefficient, kJ/(min m² K)
  double rho = 1e3;        ///< density, kg/m³
  double Cp = 0.239;       ///< heat capacity, kJ/(kg K)
  double dH = -5e4;        ///< heat of reaction, kJ/kmol
};

/// The CSTR's continuous-time dynamics: state x = (c [kmol/m³], T [K], h [m]), input
/// u = (Tc [K] coolant temperature, F [m³/min] outlet flow), disturbance F0 [m³/min]:
///   dc/dt = F0 (c0 − c)/(π r² h) − k0 e^{−E/(RT)} c
///   dT/dt = F0 (T0 − T)/(π r² h) − ΔH/(ρ Cp) k0 e^{−E/(RT)} c + 2U/(r ρ Cp) (Tc − T)
///   dh/dt = (F0 − F)/(π r²)
Vector cstr_rhs(const CstrParameters& p, const Vector& x, const Vector& u, double F0);

/// A steady state of the CSTR.
struct CstrSteadyState {
  Vector x;   ///< (c, T, h)
  Vector u;   ///< (Tc, F), F = F0
  double F0;  ///< inlet flow
};
/// The steady state with coolant temperature Tc, the inlet flow p.F0 and level h (F = F0), found
/// by Newton's method on (c, T) from the inlet conditions (the low-temperature branch). The
/// defaults give the paper's operating point c ≈ 0.878 kmol/m³, T ≈ 324.5 K. Throws
/// NumericalError if Newton fails, InvalidArgument for a non-positive Tc, p.F0 or h.
CstrSteadyState cstr_steady_state(const CstrParameters& p = {}, double Tc = 300.0,
                                  double h = 0.659);

/// The linearisation at a steady state, discretised by ZOH with `sample_time` (min), in
/// deviation variables: δx⁺ = A δx + B δu + Bp δF0, y = δx (all three states measured).
struct CstrLinearisation {
  model::LinearModel model;  ///< (A, B, C = I, D = 0)
  Matrix Bp;                 ///< 3x1: the effect of the inlet-flow disturbance
  CstrSteadyState steady;    ///< the linearisation point
  Matrix Ac, Bc, Bpc;        ///< the continuous-time Jacobians
};
CstrLinearisation cstr_linearise(const CstrParameters& p, const CstrSteadyState& steady,
                                 double sample_time = 1.0);

/// The nonlinear CSTR simulated with classical RK4 (`substeps` per sample). output() and
/// state() are in absolute units; subtract steady().x for deviation variables. The inlet flow
/// is F0(k) = parameters.F0 + Σ w(k) of the added disturbance signals (size 1).
class CstrPlant : public Plant {
 public:
  /// x0 empty: the steady state cstr_steady_state(p). sample_time in min.
  explicit CstrPlant(CstrParameters p = {}, Vector x0 = Vector(), double sample_time = 1.0,
                     int substeps = 20);
  void add_inlet_flow_disturbance(DisturbanceSignal signal);
  void set_measurement_noise(Vector stddev, std::uint64_t seed);
  void reset(Vector x0);

  Index nx() const override { return 3; }
  Index nu() const override { return 2; }
  Index ny() const override { return 3; }
  Vector state() const override { return x_; }
  Vector output() const override { return x_ + noise_; }
  void step(const Vector& u) override;
  Index sample() const override { return k_; }
  double inlet_flow(Index k) const;  ///< F0(k), m³/min
  const CstrParameters& parameters() const { return p_; }
  double sample_time() const { return dt_; }

 private:
  CstrParameters p_;
  double dt_;
  int substeps_;
  Vector x_, noise_, noise_std_;
  std::vector<DisturbanceSignal> f0_signals_;
  std::mt19937_64 rng_;
  Index k_ = 0;
};

}  // namespace trackmpc::sim
