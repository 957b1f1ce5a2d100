#include "trackmpc/estimation/offset_free_estimator.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <random>
#include <sstream>
#include <vector>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/model/riccati.hpp"
#include "trackmpc/model/structure.hpp"

namespace trackmpc::estimation {

namespace {

using Complex = std::complex<double>;

// One real pole or one conjugate pair (stored with Im > 0).
struct PoleGroup {
  Complex value;
  bool pair;
};

std::vector<PoleGroup> group_poles(const Eigen::VectorXcd& poles, Index count) {
  if (poles.size() != count) {
    throw DimensionError("poles", "expected " + std::to_string(count) +
                                      " observer poles (n + n_d), got " +
                                      std::to_string(poles.size()));
  }
  std::vector<Complex> rest(poles.data(), poles.data() + poles.size());
  for (const Complex& c : rest) {
    if (!std::isfinite(c.real()) || !std::isfinite(c.imag()) || !(std::abs(c) < 1.0)) {
      std::ostringstream os;
      os << "expected finite poles strictly inside the unit circle, got " << c;
      throw InvalidArgument("poles", os.str());
    }
  }
  std::vector<PoleGroup> groups;
  std::vector<bool> used(rest.size(), false);
  for (std::size_t i = 0; i < rest.size(); ++i) {
    if (used[i]) continue;
    used[i] = true;
    const double tol = 1e-12 * std::max(1.0, std::abs(rest[i]));
    if (std::abs(rest[i].imag()) <= tol) {
      groups.push_back({Complex(rest[i].real(), 0.0), false});
      continue;
    }
    std::size_t partner = rest.size();
    for (std::size_t j = i + 1; j < rest.size(); ++j) {
      if (!used[j] &&
          std::abs(rest[j] - std::conj(rest[i])) <= 1e-10 * std::max(1.0, std::abs(rest[i]))) {
        partner = j;
        break;
      }
    }
    if (partner == rest.size()) {
      std::ostringstream os;
      os << "complex poles must come in conjugate pairs; " << rest[i] << " has no partner";
      throw InvalidArgument("poles", os.str());
    }
    used[partner] = true;
    groups.push_back({rest[i].imag() > 0 ? rest[i] : std::conj(rest[i]), true});
  }
  return groups;
}

// Real polynomial Π(F − λI) over the groups, evaluated at the matrix F.
Matrix char_poly_at(const Matrix& F, const std::vector<PoleGroup>& groups) {
  const Index n = F.rows();
  Matrix phi = Matrix::Identity(n, n);
  const Matrix I = Matrix::Identity(n, n);
  for (const PoleGroup& g : groups) {
    if (g.pair) {
      phi = phi * (F * F - 2.0 * g.value.real() * F + std::norm(g.value) * I);
    } else {
      phi = phi * (F - g.value.real() * I);
    }
  }
  return phi;
}

// Single-input pole placement (Ackermann 1972): K = e_nᵀ 𝒞⁻¹ φ(F), eig(F − gK) = poles.
Matrix ackermann(const Matrix& F, const Matrix& g, const std::vector<PoleGroup>& groups) {
  const Index n = F.rows();
  Matrix ctrb(n, n);
  ctrb.col(0) = g;
  for (Index k = 1; k < n; ++k) ctrb.col(k) = F * ctrb.col(k - 1);
  Eigen::FullPivLU<Matrix> lu(ctrb);
  if (lu.rank() < n) {
    throw InvalidArgument("model", "pole placement needs an observable augmented pair (Ã, C̃)");
  }
  const Matrix phi = char_poly_at(F, groups);
  Matrix en = Matrix::Zero(1, n);
  en(0, n - 1) = 1.0;
  return en * lu.inverse() * phi;
}

// Multi-input pole placement by eigenvector assignment (Moore 1976; the parametric form of
// Kautsky, Nichols & Van Dooren 1985 without their conditioning optimisation): for each
// closed-loop pole λ pick (v, h) in ker [F − λI, −G], so (F − λI)v = Gh, and set K V = H, which
// gives (F − GK)v = λv. The kernel directions are drawn at random (seeded) several times and
// the best-conditioned V is kept. A pole may be repeated at most rank(G) times.
Matrix eigenvector_placement(const Matrix& F, const Matrix& G,
                             const std::vector<PoleGroup>& groups) {
  const Index n = F.rows(), m = G.cols();
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Matrix best_K;
  double best_cond = std::numeric_limits<double>::infinity();
  // Kernel bases, one per group (independent of the random draw).
  std::vector<Eigen::MatrixXcd> kernels;
  for (const PoleGroup& g : groups) {
    double smin = 0.0, smax = 0.0;
    if (g.pair) {
      Eigen::MatrixXcd M(n, n + m);
      M << F.cast<Complex>() - g.value * Eigen::MatrixXcd::Identity(n, n), -G.cast<Complex>();
      Eigen::JacobiSVD<Eigen::MatrixXcd> svd(M, Eigen::ComputeFullV);
      smax = svd.singularValues()[0];
      smin = svd.singularValues()[n - 1];
      kernels.push_back(svd.matrixV().rightCols(m));
    } else {
      // A real pole has a real kernel: compute it in real arithmetic so that v, h are real.
      Matrix M(n, n + m);
      M << F - g.value.real() * Matrix::Identity(n, n), -G;
      Eigen::JacobiSVD<Matrix> svd(M, Eigen::ComputeFullV);
      smax = svd.singularValues()[0];
      smin = svd.singularValues()[n - 1];
      kernels.push_back(svd.matrixV().rightCols(m).cast<Complex>());
    }
    if (smin <= 1e-10 * std::max(1.0, smax)) {
      throw InvalidArgument("model",
                            "pole placement needs an observable augmented pair (Ã, C̃); a mode "
                            "cannot be moved");
    }
  }
  for (int draw = 0; draw < 30; ++draw) {
    Matrix V(n, n), H(m, n);
    Index col = 0;
    for (std::size_t i = 0; i < groups.size(); ++i) {
      Eigen::VectorXcd coeff(m);
      for (Index k = 0; k < m; ++k)
        coeff[k] = Complex(gauss(rng), groups[i].pair ? gauss(rng) : 0.0);
      Eigen::VectorXcd w = kernels[i] * coeff;
      if (!groups[i].pair) {
        V.col(col) = w.head(n).real();
        H.col(col) = w.tail(m).real();
        ++col;
      } else {
        V.col(col) = w.head(n).real();
        H.col(col) = w.tail(m).real();
        V.col(col + 1) = w.head(n).imag();
        H.col(col + 1) = w.tail(m).imag();
        col += 2;
      }
    }
    Eigen::JacobiSVD<Matrix> sv(V);
    const double smin = sv.singularValues()[n - 1];
    const double cond =
        smin > 0 ? sv.singularValues()[0] / smin : std::numeric_limits<double>::infinity();
    if (cond < best_cond) {
      best_cond = cond;
      best_K = H * V.inverse();
    }
  }
  if (!(best_cond < 1e12)) {
    throw NumericalError(
        "pole placement: no well-conditioned eigenvector basis was found (is a pole repeated "
        "more often than there are measured outputs?)");
  }
  return best_K;
}

// Gain K with eig(F − GK) = poles, verified.
Matrix place(const Matrix& F, const Matrix& G, const Eigen::VectorXcd& poles) {
  const std::vector<PoleGroup> groups = group_poles(poles, F.rows());
  Matrix K = G.cols() == 1 ? ackermann(F, G, groups) : eigenvector_placement(F, G, groups);
  // Verify: match the achieved eigenvalues to the requested ones. Repeated poles are only
  // determined to about eps^(1/k) for multiplicity k, so the tolerance grows with k.
  const Eigen::VectorXcd got = Eigen::EigenSolver<Matrix>(F - G * K, false).eigenvalues();
  int kmax = 1;
  for (Index i = 0; i < poles.size(); ++i) {
    int k = 0;
    for (Index j = 0; j < poles.size(); ++j) k += std::abs(poles[i] - poles[j]) < 1e-9;
    kmax = std::max(kmax, k);
  }
  const double tol = std::max(1e-7, 10.0 * std::pow(1e-15, 1.0 / kmax)) * 10.0;
  std::vector<bool> taken(std::size_t(got.size()), false);
  for (Index i = 0; i < poles.size(); ++i) {
    Index best = -1;
    double dist = std::numeric_limits<double>::infinity();
    for (Index j = 0; j < got.size(); ++j) {
      if (!taken[std::size_t(j)] && std::abs(got[j] - poles[i]) < dist) {
        dist = std::abs(got[j] - poles[i]);
        best = j;
      }
    }
    if (best < 0 || dist > tol) {
      std::ostringstream os;
      os << "pole placement: requested pole " << poles[i] << " was placed only to within " << dist
         << " (ill-conditioned placement; move the poles apart)";
      throw NumericalError(os.str());
    }
    taken[std::size_t(best)] = true;
  }
  return K;
}

Matrix default_or(const Matrix& M, const Matrix& fallback) {
  return M.size() ? M : fallback;
}

}  // namespace

void OffsetFreeEstimator::init_common(const model::LinearModel& model,
                                      const DisturbanceModel& disturbance) {
  if (model.D().cwiseAbs().maxCoeff() != 0.0) {
    throw InvalidArgument("model",
                          "expected D = 0 (no direct feedthrough): the filter would need u(k) "
                          "before it is computed from the estimate");
  }
  check_detectable(model, disturbance);
  n_ = model.n();
  m_ = model.m();
  p_ = model.p();
  nd_ = disturbance.nd();
  dist_ = disturbance;
  aug_ = augment(model, disturbance);
}

void OffsetFreeEstimator::finish_setup() {
  const Index na = n_ + nd_;
  Matrix Acl = form_ == EstimatorForm::Predictor
                   ? Matrix(aug_.A - Lp_ * aug_.C)
                   : Matrix(aug_.A * (Matrix::Identity(na, na) - Lf_ * aug_.C));
  error_eig_ = Eigen::EigenSolver<Matrix>(Acl, false).eigenvalues();
  const double rho = error_eig_.size() ? error_eig_.cwiseAbs().maxCoeff() : 0.0;
  if (!(rho < 1.0)) {
    std::ostringstream os;
    os << "OffsetFreeEstimator: the estimation error dynamics are not Schur (spectral radius "
       << rho << ")";
    throw NumericalError(os.str());
  }
  z_ = Vector::Zero(na);
  z_pred_ = Vector::Zero(na);
  e_ = Vector::Zero(p_);
  primed_ = false;
}

OffsetFreeEstimator::OffsetFreeEstimator(const model::LinearModel& model,
                                         const DisturbanceModel& disturbance,
                                         const KalmanSettings& settings, EstimatorForm form)
    : form_(form) {
  init_common(model, disturbance);
  const Matrix Qx = default_or(settings.Qx, 1e-4 * Matrix::Identity(n_, n_));
  const Matrix Qd = default_or(settings.Qd, 1e-2 * Matrix::Identity(nd_, nd_));
  const Matrix Rv = default_or(settings.Rv, 1e-3 * Matrix::Identity(p_, p_));
  check_shape(Qx, n_, n_, "settings.Qx");
  check_shape(Qd, nd_, nd_, "settings.Qd");
  check_shape(Rv, p_, p_, "settings.Rv");
  check_positive_semidefinite(Qx, "settings.Qx");
  check_positive_semidefinite(Qd, "settings.Qd");
  check_positive_definite(Rv, "settings.Rv");
  const Index na = n_ + nd_;
  Matrix Qw = Matrix::Zero(na, na);
  Qw.topLeftCorner(n_, n_) = Qx;
  Qw.bottomRightCorner(nd_, nd_) = Qd;
  try {
    // The Kalman filter is the LQR of the dual system (Ãᵀ, C̃ᵀ).
    P_ = model::solve_dare(aug_.A.transpose(), aug_.C.transpose(), Qw, Rv);
  } catch (const InvalidArgument& e) {
    if (e.argument() == "Q") {
      throw InvalidArgument("settings.Qd",
                            std::string("the process noise blkdiag(Qx, Qd) does not excite a "
                                        "mode on the unit circle (e.g. a disturbance "
                                        "integrator), so no stationary Kalman filter exists; "
                                        "make Qd positive definite. (") +
                                e.what() + ")");
    }
    throw;
  }
  const Matrix S = aug_.C * P_ * aug_.C.transpose() + Rv;
  Lf_ = S.ldlt().solve(aug_.C * P_).transpose();  // P̃C̃ᵀS⁻¹ (S, P̃ symmetric)
  Lp_ = aug_.A * Lf_;
  finish_setup();
}

OffsetFreeEstimator::OffsetFreeEstimator(const model::LinearModel& model,
                                         const DisturbanceModel& disturbance,
                                         const ObserverPoles& poles, EstimatorForm form)
    : form_(form) {
  init_common(model, disturbance);
  if (!model::is_observable(aug_.A, aug_.C)) {
    throw InvalidArgument("disturbance",
                          "pole placement needs (Ã, C̃) observable, not only detectable; use "
                          "the Kalman constructor instead");
  }
  const Matrix F = aug_.A.transpose();
  if (form_ == EstimatorForm::Predictor) {
    // eig(Ã − L_p C̃) = eig(Ãᵀ − C̃ᵀ L_pᵀ): state feedback on the dual pair.
    Lp_ = place(F, aug_.C.transpose(), poles.poles).transpose();
    Lf_.resize(0, 0);
  } else {
    // eig(Ã(I − L_f C̃)) = eig(Ã − L_f C̃Ã): state feedback on the dual pair (Ãᵀ, (C̃Ã)ᵀ).
    Lf_ = place(F, (aug_.C * aug_.A).transpose(), poles.poles).transpose();
    Lp_ = aug_.A * Lf_;
  }
  finish_setup();
}

Status OffsetFreeEstimator::update(VectorCRef u_prev, VectorCRef y) noexcept {
  if (u_prev.size() != m_ || y.size() != p_ || !u_prev.allFinite() || !y.allFinite()) {
    return Status::InvalidInput;
  }
  if (form_ == EstimatorForm::Filter) {
    if (primed_) {
      z_pred_.noalias() = aug_.A * z_;
      z_pred_.noalias() += aug_.B * u_prev;
    } else {
      z_pred_ = z_;
    }
    e_ = y;
    e_.noalias() -= aug_.C * z_pred_;
    z_ = z_pred_;
    z_.noalias() += Lf_ * e_;
  } else {
    if (primed_) {
      z_pred_.noalias() = aug_.A * z_;
      z_pred_.noalias() += aug_.B * u_prev;
      z_pred_.noalias() += Lp_ * e_;
      z_ = z_pred_;
    }
    e_ = y;
    e_.noalias() -= aug_.C * z_;
  }
  primed_ = true;
  return Status::Ok;
}

void OffsetFreeEstimator::reset(VectorCRef x, VectorCRef d) {
  check_size(x, n_, "x");
  check_size(d, nd_, "d");
  check_finite(x, "x");
  check_finite(d, "d");
  z_.head(n_) = x;
  z_.tail(nd_) = d;
  e_.setZero();
  primed_ = false;
}

}  // namespace trackmpc::estimation
