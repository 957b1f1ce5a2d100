// Disturbance models, the detectability test of theory.md D and the offset-free estimators.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <random>

#include "support/alloc_counter.hpp"
#include "trackmpc/core.hpp"
#include "trackmpc/estimation.hpp"
#include "trackmpc/model.hpp"
#include "trackmpc/sim/plant.hpp"

using namespace trackmpc;
using namespace trackmpc::estimation;
using trackmpc::model::LinearModel;

namespace {

LinearModel seed_model() {
  Matrix A(2, 2), B(2, 2), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0, 0.5, 1, 0.5;
  C << 1, 0;
  return LinearModel(A, B, C);
}

// A stable two-output plant (n = 3, m = 2, p = 2) for the MIMO cases.
LinearModel mimo_model() {
  Matrix A(3, 3), B(3, 2), C(2, 3);
  A << 0.9, 0.2, 0, 0, 0.7, 0.1, 0.1, 0, 0.5;
  B << 1, 0, 0.5, 1, 0, 0.3;
  C << 1, 0, 0, 0, 1, 1;
  return LinearModel(A, B, C);
}

template <class F>
std::pair<std::string, std::string> error_of(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return {e.argument(), e.what()};
  } catch (const std::exception& e) {
    return {"other", e.what()};
  }
  return {"none", ""};
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST(DisturbanceModel, FactoriesAndAugmentation) {
  const LinearModel model = seed_model();
  const DisturbanceModel out = output_disturbance(model);
  EXPECT_EQ(out.nd(), 1);
  EXPECT_EQ(out.Bd, Matrix::Zero(2, 1));
  EXPECT_EQ(out.Dd, Matrix::Identity(1, 1));
  const DisturbanceModel in = input_disturbance(model, {1});
  EXPECT_EQ(in.Bd, model.B().col(1));
  EXPECT_EQ(in.Dd, Matrix::Zero(1, 1));
  const AugmentedModel aug = augment(model, in);
  ASSERT_EQ(aug.A.rows(), 3);
  EXPECT_EQ(aug.A.topLeftCorner(2, 2), model.A());
  EXPECT_EQ(aug.A.topRightCorner(2, 1), model.B().col(1));
  EXPECT_EQ(aug.A(2, 2), 1.0);
  EXPECT_EQ(aug.A.bottomLeftCorner(1, 2), Matrix::Zero(1, 2));
  EXPECT_EQ(aug.B.topRows(2), model.B());
  EXPECT_EQ(aug.B.bottomRows(1), Matrix::Zero(1, 2));
  EXPECT_EQ(aug.C, (Matrix(1, 3) << 1, 0, 0).finished());
  EXPECT_EQ(error_of([&] { input_disturbance(model, {}); }).first, "input_columns");
  EXPECT_EQ(error_of([&] { input_disturbance(model, {2}); }).first, "input_columns");
  EXPECT_EQ(error_of([&] { input_disturbance(model, {0, 0}); }).first, "input_columns");
  EXPECT_EQ(error_of([&] { input_disturbance(model, {-1}); }).first, "input_columns");
}

TEST(Detectability, SeedDoubleIntegratorOutputDisturbanceFailsInputPasses) {
  // theory.md D "On the example": B_d = 0, C_d = 1 fails the rank test (rank 2 < 3); B_d = B[:,0]
  // passes.
  const LinearModel model = seed_model();
  const auto [arg, msg] = error_of([&] { check_detectable(model, output_disturbance(model)); });
  EXPECT_EQ(arg, "disturbance");
  EXPECT_TRUE(contains(msg, "rank [[A - I, Bd], [C, Dd]] = 2 < n + n_d = 3")) << msg;
  EXPECT_TRUE(contains(msg, "input_disturbance(model, {0})")) << msg;
  EXPECT_NO_THROW(check_detectable(model, input_disturbance(model, {0})));
  // The estimator refuses the failing model with the same message.
  const auto [arg2, msg2] =
      error_of([&] { OffsetFreeEstimator est(model, output_disturbance(model)); });
  EXPECT_EQ(arg2, "disturbance");
  EXPECT_TRUE(contains(msg2, "input_disturbance(model, {0})")) << msg2;
  // Cross-check with the model layer: (Ã, C̃) itself is (not) detectable.
  const AugmentedModel bad = augment(model, output_disturbance(model));
  const AugmentedModel good = augment(model, input_disturbance(model, {0}));
  EXPECT_FALSE(model::is_detectable(bad.A, bad.C));
  EXPECT_TRUE(model::is_detectable(good.A, good.C));
}

TEST(Detectability, OtherConditionsNamed) {
  const LinearModel model = seed_model();
  // n_d > p.
  const auto [arg, msg] = error_of([&] {
    check_detectable(model, input_disturbance(model, {0, 1}));
  });
  EXPECT_EQ(arg, "disturbance");
  EXPECT_TRUE(contains(msg, "n_d = 2")) << msg;
  EXPECT_TRUE(contains(msg, "p = 1")) << msg;
  // (A, C) not detectable: the double integrator seen only through its velocity.
  const LinearModel vel(model.A(), model.B(), (Matrix(1, 2) << 0, 1).finished());
  const auto [arg2, msg2] = error_of([&] { check_detectable(vel, input_disturbance(vel, {0})); });
  EXPECT_EQ(arg2, "model");
  EXPECT_TRUE(contains(msg2, "(A, C) is not detectable")) << msg2;
  // Shapes.
  DisturbanceModel wrong{Matrix::Zero(3, 1), Matrix::Zero(1, 1)};
  EXPECT_EQ(error_of([&] { check_detectable(model, wrong); }).first, "disturbance.Bd");
  wrong = {Matrix::Zero(2, 1), Matrix::Zero(2, 1)};
  EXPECT_EQ(error_of([&] { check_detectable(model, wrong); }).first, "disturbance.Dd");
  // A stable plant: the output disturbance model is fine (Pannocchia–Rawlings default).
  EXPECT_NO_THROW(check_detectable(mimo_model(), output_disturbance(mimo_model())));
}

namespace {
// Errors of the estimate against the true plant after `steps` samples of random inputs. Both
// forms' x̂ after update(u(k−1), y(k)) refer to x(k): x̂(k|k) (filter) or x̂(k|k−1) (predictor).
std::pair<double, double> converge(OffsetFreeEstimator& est, const LinearModel& plant_model,
                                   const Matrix& Bw, const Matrix& Dw, const Vector& d, int steps) {
  sim::LtiPlant plant(plant_model, Vector::Constant(plant_model.n(), 0.3));
  plant.add_disturbance(sim::DisturbanceSignal::constant(d), Bw, Dw);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> U(-0.2, 0.2);
  Vector u = Vector::Zero(plant.nu());
  Vector x_prev = plant.state();
  for (int k = 0; k < steps; ++k) {
    x_prev = plant.state();
    EXPECT_EQ(est.update(u, plant.output()), Status::Ok);
    for (Index i = 0; i < u.size(); ++i) u[i] = U(rng);
    plant.step(u);
  }
  // Filter: x̂ = x̂(k|k) ≈ x(k) = x_prev. Predictor: x̂ = x̂(k|k−1) ≈ x(k) as well.
  return {(est.x_hat() - x_prev).cwiseAbs().maxCoeff(), (est.d_hat() - d).cwiseAbs().maxCoeff()};
}
}  // namespace

TEST(OffsetFreeEstimator, KalmanConvergesToConstantInputDisturbance) {
  // Model = plant; a constant disturbance enters like input 0: the estimate converges exactly.
  const LinearModel model = seed_model();
  const DisturbanceModel dm = input_disturbance(model, {0});
  const Vector d = Vector::Constant(1, 0.07);
  for (EstimatorForm form : {EstimatorForm::Filter, EstimatorForm::Predictor}) {
    OffsetFreeEstimator est(model, dm, KalmanSettings{}, form);
    const auto [ex, ed] = converge(est, model, model.B().col(0), Matrix(), d, 400);
    EXPECT_LT(ex, 1e-8) << int(form);
    EXPECT_LT(ed, 1e-8) << int(form);
    EXPECT_LT(est.error_eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  }
  // MIMO with output disturbances on a stable plant.
  const LinearModel mm = mimo_model();
  const Vector d2 = (Vector(2) << 0.3, -0.2).finished();
  OffsetFreeEstimator est2(mm, output_disturbance(mm));
  const auto [ex2, ed2] = converge(est2, mm, Matrix::Zero(3, 2), Matrix::Identity(2, 2), d2, 600);
  EXPECT_LT(ex2, 1e-8);
  EXPECT_LT(ed2, 1e-8);
}

TEST(OffsetFreeEstimator, KalmanGainMatchesTheDualRiccatiAndFormsAgree) {
  const LinearModel model = mimo_model();
  const DisturbanceModel dm = output_disturbance(model);
  KalmanSettings ks;
  ks.Qx = 0.01 * Matrix::Identity(3, 3);
  ks.Qd = (Matrix(2, 2) << 0.5, 0.1, 0.1, 0.2).finished();
  ks.Rv = (Matrix(2, 2) << 0.02, 0, 0, 0.05).finished();
  OffsetFreeEstimator f(model, dm, ks, EstimatorForm::Filter);
  OffsetFreeEstimator p(model, dm, ks, EstimatorForm::Predictor);
  const AugmentedModel& a = f.augmented();
  const Matrix& P = f.covariance();
  Matrix Qw = Matrix::Zero(5, 5);
  Qw.topLeftCorner(3, 3) = ks.Qx;
  Qw.bottomRightCorner(2, 2) = ks.Qd;
  // P̃ solves the filter Riccati equation P = ÃPÃᵀ − ÃPC̃ᵀ(C̃PC̃ᵀ+R)⁻¹C̃PÃᵀ + Q_w.
  const Matrix S = a.C * P * a.C.transpose() + ks.Rv;
  const Matrix res = a.A * P * a.A.transpose() -
                     a.A * P * a.C.transpose() * S.inverse() * a.C * P * a.A.transpose() + Qw - P;
  EXPECT_LT(res.norm(), 1e-10 * P.norm());
  EXPECT_LT((f.filter_gain() - P * a.C.transpose() * S.inverse()).norm(), 1e-12);
  EXPECT_LT((f.predictor_gain() - a.A * f.filter_gain()).norm(), 1e-12);
  // The two forms are the same filter: the predictor's ẑ(k|k−1) is the filter's prior
  // ẑ(k|k) − L_f e(k), and the innovations coincide (theory.md D).
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  Vector u = Vector::Zero(2), y(2);
  for (int k = 0; k < 50; ++k) {
    for (Index i = 0; i < 2; ++i) y[i] = g(rng);
    ASSERT_EQ(f.update(u, y), Status::Ok);
    ASSERT_EQ(p.update(u, y), Status::Ok);
    EXPECT_LT((f.innovation() - p.innovation()).norm(), 1e-10 * (1 + y.norm())) << k;
    Vector zf(5), zp(5);
    zf << f.x_hat(), f.d_hat();
    zp << p.x_hat(), p.d_hat();
    EXPECT_LT((zf - f.filter_gain() * f.innovation() - zp).norm(), 1e-10 * (1 + zf.norm())) << k;
    for (Index i = 0; i < 2; ++i) u[i] = g(rng);
  }
}

TEST(OffsetFreeEstimator, PolePlacementSisoAndMimo) {
  // SISO (p = 1): Ackermann on the dual; a deadbeat observer (all poles at 0) reconstructs the
  // state and the disturbance exactly after n + n_d = 3 samples.
  const LinearModel model = seed_model();
  const DisturbanceModel dm = input_disturbance(model, {0});
  const Vector d = Vector::Constant(1, -0.05);
  for (EstimatorForm form : {EstimatorForm::Filter, EstimatorForm::Predictor}) {
    ObserverPoles poles{Eigen::VectorXcd::Zero(3)};
    OffsetFreeEstimator est(model, dm, poles, form);
    EXPECT_LT(est.error_eigenvalues().cwiseAbs().maxCoeff(), 1e-3);
    const auto [ex, ed] = converge(est, model, model.B().col(0), Matrix(), d, 4);
    EXPECT_LT(ex, 1e-9) << int(form);
    EXPECT_LT(ed, 1e-9) << int(form);
    // Distinct poles with a complex pair are placed to 1e-9.
    Eigen::VectorXcd req(3);
    req << std::complex<double>(0.5, 0.2), std::complex<double>(0.5, -0.2), 0.3;
    OffsetFreeEstimator est2(model, dm, ObserverPoles{req}, form);
    for (Index i = 0; i < 3; ++i) {
      EXPECT_LT((est2.error_eigenvalues().array() - req[i]).abs().minCoeff(), 1e-9);
    }
    const auto [ex2, ed2] = converge(est2, model, model.B().col(0), Matrix(), d, 200);
    EXPECT_LT(ed2, 1e-9);
    EXPECT_LT(ex2, 1e-9);
  }
  // MIMO (p = 2): eigenvector assignment, including a pole repeated twice (= p).
  const LinearModel mm = mimo_model();
  Eigen::VectorXcd req(5);
  req << std::complex<double>(0.4, 0.3), std::complex<double>(0.4, -0.3), 0.2, 0.2, -0.1;
  for (EstimatorForm form : {EstimatorForm::Filter, EstimatorForm::Predictor}) {
    OffsetFreeEstimator est(mm, output_disturbance(mm), ObserverPoles{req}, form);
    for (Index i = 0; i < 5; ++i) {
      EXPECT_LT((est.error_eigenvalues().array() - req[i]).abs().minCoeff(), 1e-6) << i;
    }
    const Vector d2 = (Vector(2) << 0.3, -0.2).finished();
    const auto [ex, ed] = converge(est, mm, Matrix::Zero(3, 2), Matrix::Identity(2, 2), d2, 200);
    EXPECT_LT(ex, 1e-9);
    EXPECT_LT(ed, 1e-9);
  }
}

TEST(OffsetFreeEstimator, BadInput) {
  const LinearModel model = seed_model();
  const DisturbanceModel dm = input_disturbance(model, {0});
  OffsetFreeEstimator est(model, dm);
  est.reset((Vector(2) << 1, 2).finished(), Vector::Constant(1, 3));
  const Vector u = Vector::Zero(2);
  Vector y = Vector::Constant(1, 1.0);
  y[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(est.update(u, y), Status::InvalidInput);
  EXPECT_EQ(est.update(u, Vector::Zero(2)), Status::InvalidInput);
  EXPECT_EQ(est.update(Vector::Zero(3), Vector::Zero(1)), Status::InvalidInput);
  Vector un = u;
  un[1] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(est.update(un, Vector::Zero(1)), Status::InvalidInput);
  EXPECT_EQ(est.x_hat(), (Vector(2) << 1, 2).finished());  // unchanged
  EXPECT_EQ(est.d_hat()[0], 3.0);
  EXPECT_THROW(est.reset(Vector::Zero(3), Vector::Zero(1)), DimensionError);
  EXPECT_THROW(est.reset(Vector::Zero(2), Vector::Zero(2)), DimensionError);
  EXPECT_THROW(est.reset(Vector::Constant(2, std::nan("")), Vector::Zero(1)), InvalidArgument);
  // Settings.
  KalmanSettings ks;
  ks.Qx = Matrix::Identity(3, 3);
  EXPECT_EQ(error_of([&] { OffsetFreeEstimator e(model, dm, ks); }).first, "settings.Qx");
  ks = {};
  ks.Rv = Matrix::Zero(1, 1);
  EXPECT_EQ(error_of([&] { OffsetFreeEstimator e(model, dm, ks); }).first, "settings.Rv");
  ks = {};
  ks.Qd = -Matrix::Identity(1, 1);
  EXPECT_EQ(error_of([&] { OffsetFreeEstimator e(model, dm, ks); }).first, "settings.Qd");
  ks = {};
  ks.Qd = Matrix::Zero(1, 1);  // the disturbance integrator is not excited: no stationary KF
  const auto [arg, msg] = error_of([&] { OffsetFreeEstimator e(model, dm, ks); });
  EXPECT_EQ(arg, "settings.Qd") << msg;
  // Poles.
  EXPECT_EQ(error_of([&] {
              OffsetFreeEstimator e(model, dm, ObserverPoles{Eigen::VectorXcd::Zero(2)});
            }).first,
            "poles");
  Eigen::VectorXcd bad(3);
  bad << 0.1, 0.2, 1.1;
  EXPECT_EQ(error_of([&] { OffsetFreeEstimator e(model, dm, ObserverPoles{bad}); }).first, "poles");
  bad << 0.1, 0.2, std::complex<double>(0.1, 0.2);
  EXPECT_EQ(error_of([&] { OffsetFreeEstimator e(model, dm, ObserverPoles{bad}); }).first, "poles");
  // A model with feedthrough is refused.
  const LinearModel withD(model.A(), model.B(), model.C(), Matrix::Ones(1, 2));
  EXPECT_EQ(error_of([&] { OffsetFreeEstimator e(withD, dm); }).first, "model");
}

TEST(OffsetFreeEstimator, UpdateDoesNotAllocate) {
  const LinearModel mm = mimo_model();
  OffsetFreeEstimator kf(mm, output_disturbance(mm));
  OffsetFreeEstimator kp(mm, output_disturbance(mm), KalmanSettings{}, EstimatorForm::Predictor);
  Vector u = Vector::Zero(2), y = Vector::Zero(2);
  double sink = 0.0;
  {
    test::AllocationCounter counter;
    for (int k = 0; k < 1000; ++k) {
      y[0] = std::sin(0.1 * k);
      y[1] = std::cos(0.07 * k);
      u[0] = 0.01 * k;
      sink += double(kf.update(u, y) == Status::Ok) + double(kp.update(u, y) == Status::Ok);
      sink += kf.d_hat()[0] + kp.x_hat()[1];
    }
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_TRUE(std::isfinite(sink));
}
