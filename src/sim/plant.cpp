#include "trackmpc/sim/plant.hpp"

#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::sim {

// ---------------------------------------------------------------- DisturbanceSignal

DisturbanceSignal DisturbanceSignal::constant(Vector value) {
  return DisturbanceSignal{std::move(value), Vector(), 0};
}
DisturbanceSignal DisturbanceSignal::step(Vector value, Index start) {
  return DisturbanceSignal{std::move(value), Vector(), start};
}
DisturbanceSignal DisturbanceSignal::ramp(Vector slope_per_sample, Index start) {
  const Index n = slope_per_sample.size();
  return DisturbanceSignal{Vector::Zero(n), std::move(slope_per_sample), start};
}

void DisturbanceSignal::at_into(Index k, VectorRef w) const noexcept {
  if (k < start) {
    w.setZero();
    return;
  }
  w = value;
  if (slope.size()) w += slope * double(k - start);
}

Vector DisturbanceSignal::at(Index k) const {
  if (k < start) return Vector::Zero(value.size());
  Vector w = value;
  if (slope.size()) w += slope * double(k - start);
  return w;
}

namespace {
void check_signal(const DisturbanceSignal& s) {
  if (s.value.size() == 0) {
    throw DimensionError("signal.value", "expected a non-empty vector, got size 0");
  }
  check_finite(s.value, "signal.value");
  if (s.slope.size()) {
    check_size(s.slope, s.value.size(), "signal.slope");
    check_finite(s.slope, "signal.slope");
  }
  if (s.start < 0) throw InvalidArgument("signal.start", "expected a sample index >= 0");
}

// v += stddev ∘ N(0, I) (no allocation).
void add_draw(std::mt19937_64& rng, const Vector& stddev, VectorRef v) {
  std::normal_distribution<double> g(0.0, 1.0);
  for (Index i = 0; i < v.size(); ++i) v[i] += stddev[i] * g(rng);
}

void check_stddev(const Vector& s, Index size) {
  check_size(s, size, "stddev");
  for (Index i = 0; i < s.size(); ++i) {
    if (!(s[i] >= 0.0) || !std::isfinite(s[i])) {
      throw InvalidArgument("stddev", "expected finite standard deviations >= 0");
    }
  }
}
}  // namespace

// ---------------------------------------------------------------- LtiPlant

LtiPlant::LtiPlant(model::LinearModel model, Vector x0) : model_(std::move(model)), rng_(1) {
  reset(x0.size() ? std::move(x0) : Vector::Zero(model_.n()));
}

void LtiPlant::reset(Vector x0) {
  check_size(x0, model_.n(), "x0");
  check_finite(x0, "x0");
  x_ = std::move(x0);
  u_held_ = Vector::Zero(model_.m());
  xn_ = Vector::Zero(model_.n());  // step()'s workspace: sized here, not on the first step
  k_ = 0;
  draw_noise();
}

void LtiPlant::add_disturbance(DisturbanceSignal signal, Matrix Bw, Matrix Dw) {
  check_signal(signal);
  const Index nw = signal.size();
  check_shape(Bw, model_.n(), nw, "Bw");
  check_finite(Bw, "Bw");
  if (Dw.size() == 0) Dw = Matrix::Zero(model_.p(), nw);
  check_shape(Dw, model_.p(), nw, "Dw");
  check_finite(Dw, "Dw");
  channels_.push_back({std::move(signal), std::move(Bw), std::move(Dw), Vector::Zero(nw)});
}

void LtiPlant::set_measurement_noise(Vector stddev, std::uint64_t seed) {
  check_stddev(stddev, model_.p());
  noise_std_ = std::move(stddev);
  rng_.seed(seed);
  draw_noise();
}

void LtiPlant::set_process_noise(Vector stddev, std::uint64_t seed) {
  check_size(stddev, model_.n(), "stddev");
  check_stddev(stddev, model_.n());
  process_std_ = std::move(stddev);
  process_rng_.seed(seed);
}

void LtiPlant::draw_noise() {
  if (noise_.size() != model_.p()) noise_ = Vector::Zero(model_.p());
  noise_.setZero();
  if (noise_std_.size()) add_draw(rng_, noise_std_, noise_);
}

void LtiPlant::output_into(VectorRef y) const {
  y.noalias() = model_.C() * x_;
  y.noalias() += model_.D() * u_held_;
  y += noise_;
  for (const Channel& c : channels_) {
    c.signal.at_into(k_, c.w);
    y.noalias() += c.Dw * c.w;
  }
}

Vector LtiPlant::output() const {
  Vector y(model_.p());
  output_into(y);
  return y;
}

void LtiPlant::step(const Vector& u) {
  check_size(u, model_.m(), "u");
  xn_.noalias() = model_.A() * x_;
  xn_.noalias() += model_.B() * u;
  for (const Channel& c : channels_) {
    c.signal.at_into(k_, c.w);
    xn_.noalias() += c.Bw * c.w;
  }
  if (process_std_.size()) add_draw(process_rng_, process_std_, xn_);
  x_.swap(xn_);
  u_held_ = u;
  ++k_;
  draw_noise();
}

// ---------------------------------------------------------------- CSTR

Vector cstr_rhs(const CstrParameters& p, const Vector& x, const Vector& u, double F0) {
  const double c = x[0], T = x[1], h = x[2], Tc = u[0], F = u[1];
  const double area = M_PI * p.r * p.r;
  const double rate = p.k0 * std::exp(-p.E_over_R / T) * c;
  const double rhoCp = p.rho * p.Cp;
  Vector dx(3);
  dx[0] = F0 * (p.c0 - c) / (area * h) - rate;
  dx[1] = F0 * (p.T0 - T) / (area * h) - p.dH / rhoCp * rate + 2.0 * p.U / (p.r * rhoCp) * (Tc - T);
  dx[2] = (F0 - F) / area;
  return dx;
}

namespace {
// ∂f/∂(x, u, F0) at (x, u, F0): analytic derivatives of cstr_rhs (3 x 6).
Matrix cstr_jacobian(const CstrParameters& p, const Vector& x, const Vector& u, double F0) {
  const double c = x[0], T = x[1], h = x[2];
  (void)u;
  const double area = M_PI * p.r * p.r;
  const double k = p.k0 * std::exp(-p.E_over_R / T);
  const double kT = k * p.E_over_R / (T * T);  // dk/dT
  const double rhoCp = p.rho * p.Cp;
  const double g = 2.0 * p.U / (p.r * rhoCp);
  const double q = F0 / (area * h);  // dilution rate
  Matrix J = Matrix::Zero(3, 6);
  J(0, 0) = -q - k;
  J(0, 1) = -kT * c;
  J(0, 2) = -q * (p.c0 - c) / h;
  J(0, 5) = (p.c0 - c) / (area * h);
  J(1, 0) = -p.dH / rhoCp * k;
  J(1, 1) = -q - p.dH / rhoCp * kT * c - g;
  J(1, 2) = -q * (p.T0 - T) / h;
  J(1, 3) = g;
  J(1, 5) = (p.T0 - T) / (area * h);
  J(2, 4) = -1.0 / area;
  J(2, 5) = 1.0 / area;
  return J;
}
}  // namespace

CstrSteadyState cstr_steady_state(const CstrParameters& p, double Tc, double h) {
  const double F0 = p.F0;
  check_positive(F0, "p.F0");
  check_positive(h, "h");
  check_positive(Tc, "Tc");
  // Newton on (c, T) with h fixed and F = F0; start from the inlet conditions, which sits on
  // the low-temperature branch the paper operates on.
  Vector x(3), u(2);
  x << p.c0, Tc, h;
  u << Tc, F0;
  for (int it = 0; it < 100; ++it) {
    const Vector f = cstr_rhs(p, x, u, F0);
    if (f.head(2).norm() < 1e-12 * (1.0 + x.head(2).norm())) {
      return CstrSteadyState{x, u, F0};
    }
    const Matrix J = cstr_jacobian(p, x, u, F0).topLeftCorner(2, 2);
    Vector dx = J.partialPivLu().solve(-f.head(2));
    // Damping keeps the iteration on the physical side (c > 0, T > 0).
    double t = 1.0;
    while (t > 1e-4 && (x[0] + t * dx[0] <= 0.0 || x[1] + t * dx[1] <= 0.0)) t *= 0.5;
    x.head(2) += t * dx;
  }
  throw NumericalError("cstr_steady_state: Newton's method did not converge");
}

CstrLinearisation cstr_linearise(const CstrParameters& p, const CstrSteadyState& s,
                                 double sample_time) {
  check_size(s.x, 3, "steady.x");
  check_size(s.u, 2, "steady.u");
  const Matrix J = cstr_jacobian(p, s.x, s.u, s.F0);
  const Matrix Ac = J.leftCols(3);
  Matrix Bc_all = J.rightCols(3);  // (Tc, F, F0)
  const auto [A, Ball] = model::discretize_zoh(Ac, Bc_all, sample_time);
  model::LinearModel lin(A, Ball.leftCols(2), Matrix::Identity(3, 3), Matrix(), sample_time);
  return CstrLinearisation{std::move(lin),     Ball.rightCols(1), s, Ac,
                           J.middleCols(3, 2), J.rightCols(1)};
}

CstrPlant::CstrPlant(CstrParameters p, Vector x0, double sample_time, int substeps)
    : p_(p), dt_(sample_time), substeps_(substeps), rng_(1) {
  check_positive(sample_time, "sample_time");
  if (substeps < 1) throw InvalidArgument("substeps", "expected >= 1");
  reset(x0.size() ? std::move(x0) : cstr_steady_state(p_).x);
}

void CstrPlant::reset(Vector x0) {
  check_size(x0, 3, "x0");
  check_finite(x0, "x0");
  if (!(x0[1] > 0.0) || !(x0[2] > 0.0)) {
    throw InvalidArgument("x0", "expected a positive temperature and level");
  }
  x_ = std::move(x0);
  k_ = 0;
  noise_ = Vector::Zero(3);
  if (noise_std_.size()) add_draw(rng_, noise_std_, noise_);
}

void CstrPlant::add_inlet_flow_disturbance(DisturbanceSignal signal) {
  check_signal(signal);
  check_size(signal.value, 1, "signal.value");
  f0_signals_.push_back(std::move(signal));
}

void CstrPlant::set_measurement_noise(Vector stddev, std::uint64_t seed) {
  check_stddev(stddev, 3);
  noise_std_ = std::move(stddev);
  rng_.seed(seed);
  noise_ = Vector::Zero(3);
  add_draw(rng_, noise_std_, noise_);
}

double CstrPlant::inlet_flow(Index k) const {
  double F0 = p_.F0;
  for (const DisturbanceSignal& s : f0_signals_) F0 += s.at(k)[0];
  return F0;
}

void CstrPlant::step(const Vector& u) {
  check_size(u, 2, "u");
  check_finite(u, "u");
  const double F0 = inlet_flow(k_);
  const double h = dt_ / substeps_;
  Vector x = x_;
  for (int i = 0; i < substeps_; ++i) {  // classical RK4, input held (ZOH)
    const Vector k1 = cstr_rhs(p_, x, u, F0);
    const Vector k2 = cstr_rhs(p_, x + 0.5 * h * k1, u, F0);
    const Vector k3 = cstr_rhs(p_, x + 0.5 * h * k2, u, F0);
    const Vector k4 = cstr_rhs(p_, x + h * k3, u, F0);
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  if (!x.allFinite() || !(x[2] > 0.0)) {
    std::ostringstream os;
    os << "CstrPlant::step: the simulation left the physical range (level h = " << x[2]
       << " m); the tank ran empty or overflowed";
    throw NumericalError(os.str());
  }
  x_ = x;
  ++k_;
  noise_ = Vector::Zero(3);
  if (noise_std_.size()) add_draw(rng_, noise_std_, noise_);
}

}  // namespace trackmpc::sim
