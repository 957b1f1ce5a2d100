#pragma once
// Steady-state observers of the augmented model (10) for offset-free MPC (theory.md D).
#include "trackmpc/core/status.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/estimation/disturbance_model.hpp"
#include "trackmpc/model/linear_model.hpp"

#include <Eigen/Core>

namespace trackmpc::estimation {

/// Covariances of the steady-state Kalman filter on the augmented model. An empty matrix means
/// the default. Units: those of the state / disturbance / output squared, per sample.
struct KalmanSettings {
  Matrix Qx;  ///< n x n process noise on x (⪰ 0); default 1e-4·I_n (the model is trusted)
  Matrix Qd;  ///< n_d x n_d noise driving d (⪰ 0); default 1e-2·I_{n_d}. Larger: faster d̂, the
              ///< effective integral gain (theory.md D)
  Matrix Rv;  ///< p x p measurement noise (≻ 0); default 1e-3·I_p
};

/// Observer poles for the pole-placement constructor: n + n_d eigenvalues of the estimation
/// error dynamics (complex ones in conjugate pairs, all inside the unit circle).
struct ObserverPoles {
  Eigen::VectorXcd poles;
};

/// Filter (current) form: update() returns ẑ(k|k), using y(k). Predictor form: update()
/// returns ẑ(k|k−1), which does not depend on y(k) (a one-sample computational delay).
enum class EstimatorForm { Filter, Predictor };

/// Estimates z = (x, d) of the augmented model (10) from the inputs applied and the outputs
/// measured. Set-up (constructors) allocates and throws; update() is real-time safe.
///
///   Filter form:    ẑ⁻ = Ã ẑ + B̃ u(k−1);   ẑ = ẑ⁻ + L_f (y(k) − C̃ ẑ⁻)
///   Predictor form: ẑ = Ã ẑ + B̃ u(k−1) + L_p e(k−1);   e(k) = y(k) − C̃ ẑ
/// with L_p = Ã L_f; the error dynamics are Ã(I − L_f C̃) (filter) and Ã − L_p C̃ (predictor),
/// which have the same eigenvalues, and both are checked to be Schur at set-up.
/// The first update() after construction or reset() takes the current estimate as the prior
/// ẑ(k|k−1) and ignores u_prev.
class OffsetFreeEstimator {
 public:
  /// Steady-state Kalman filter: P̃ = DARE(Ãᵀ, C̃ᵀ, blkdiag(Qx, Qd), Rv),
  /// L_f = P̃C̃ᵀ(C̃P̃C̃ᵀ + Rv)⁻¹ (theory.md D). Throws InvalidArgument (check_detectable) if
  /// (Ã, C̃) is not detectable, naming "settings.Qx" etc. for bad covariances, and naming "model"
  /// if D ≠ 0 (the filter form would need u(k) before it is computed).
  OffsetFreeEstimator(const model::LinearModel& model, const DisturbanceModel& disturbance,
                      const KalmanSettings& settings = {},
                      EstimatorForm form = EstimatorForm::Filter);

  /// Pole placement: the gain is chosen so that the error dynamics have exactly the given
  /// eigenvalues (see docs/estimation.md for the method). Needs (Ã, C̃) observable (and, in the
  /// filter form, (Ã, C̃Ã) observable, i.e. no pole at 0 of Ã unobservable); throws
  /// InvalidArgument naming "poles" if they are not n + n_d values inside the unit circle in
  /// conjugate pairs, NumericalError if the placement cannot be achieved accurately.
  OffsetFreeEstimator(const model::LinearModel& model, const DisturbanceModel& disturbance,
                      const ObserverPoles& poles, EstimatorForm form = EstimatorForm::Filter);

  /// Real-time safe (no allocation, never throws). u_prev: the input applied during the last
  /// sample (size m); y: the new measurement (size p). Wrong sizes or non-finite entries return
  /// Status::InvalidInput and leave the estimate unchanged; otherwise Status::Ok.
  Status update(VectorCRef u_prev, VectorCRef y) noexcept;

  /// Sets the estimate (the prior for the next measurement). Throws DimensionError /
  /// InvalidArgument for wrong sizes or non-finite entries (set-up code).
  void reset(VectorCRef x, VectorCRef d);

  /// Estimated state x̂ (size n) and disturbance d̂ (size n_d): views into the estimator.
  auto x_hat() const noexcept { return z_.head(n_); }
  auto d_hat() const noexcept { return z_.tail(nd_); }
  /// Last innovation y − C̃ẑ(k|k−1) (size p).
  const Vector& innovation() const noexcept { return e_; }

  EstimatorForm form() const noexcept { return form_; }
  const AugmentedModel& augmented() const noexcept { return aug_; }
  const DisturbanceModel& disturbance() const noexcept { return dist_; }
  /// Filter gain L_f ((n+n_d) x p); for the pole-placement predictor form it is empty.
  const Matrix& filter_gain() const noexcept { return Lf_; }
  /// Predictor gain L_p = Ã L_f ((n+n_d) x p).
  const Matrix& predictor_gain() const noexcept { return Lp_; }
  /// eig of the estimation error dynamics.
  const Eigen::VectorXcd& error_eigenvalues() const noexcept { return error_eig_; }
  /// Stationary Kalman covariance P̃ (prior); empty for pole placement.
  const Matrix& covariance() const noexcept { return P_; }
  Index n() const noexcept { return n_; }
  Index m() const noexcept { return m_; }
  Index p() const noexcept { return p_; }
  Index nd() const noexcept { return nd_; }

 private:
  void init_common(const model::LinearModel& model, const DisturbanceModel& disturbance);
  void finish_setup();

  Index n_ = 0, m_ = 0, p_ = 0, nd_ = 0;
  EstimatorForm form_;
  DisturbanceModel dist_;
  AugmentedModel aug_;
  Matrix Lf_, Lp_, P_;
  Eigen::VectorXcd error_eig_;
  // State and workspace (sized at set-up).
  Vector z_, z_pred_, e_;
  bool primed_ = false;  // false: the next update() uses z_ as the prior and ignores u_prev
};

}  // namespace trackmpc::estimation
