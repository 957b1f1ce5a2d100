// Python bindings of the estimation layer: disturbance models (10) and offset-free estimators.
#include "bindings.hpp"
#include "trackmpc/estimation.hpp"

namespace trackmpc::python {

void bind_estimation(py::module_& m) {
  using namespace trackmpc::estimation;
  // One type for the estimators and the MPC controllers (bound before bind_mpc, whose default
  // arguments are DisturbanceModel{}).
  py::class_<DisturbanceModel>(m, "DisturbanceModel",
                               "B_d, D_d of (10): x+ = Ax + Bu + B_d d, y = Cx + Du + D_d d, and "
                               "the bound |d_i| <= d_max_i (empty: none) that the MPC "
                               "controllers need for their terminal set; the estimators ignore it.")
      .def(py::init([](Matrix Bd, Matrix Dd, Vector d_max) {
             return DisturbanceModel{std::move(Bd), std::move(Dd), std::move(d_max)};
           }),
           py::arg("Bd"), py::arg("Dd"), py::arg("d_max") = Vector())
      .def_readwrite("Bd", &DisturbanceModel::Bd)
      .def_readwrite("Dd", &DisturbanceModel::Dd)
      .def_readwrite("d_max", &DisturbanceModel::d_max)
      .def_property_readonly("nd", &DisturbanceModel::nd);
  m.def("output_disturbance", &output_disturbance, py::arg("model"),
        "B_d = 0, D_d = I_p (the seed's default).");
  m.def("input_disturbance", &input_disturbance, py::arg("model"), py::arg("input_columns"),
        "B_d = B[:, input_columns], D_d = 0.");
  m.def("check_detectable", &check_detectable, py::arg("model"), py::arg("disturbance"),
        "Raises InvalidArgument naming the failed condition unless (Ã, C̃) is detectable.");

  py::class_<KalmanSettings>(m, "KalmanSettings")
      .def(py::init([](Matrix Qx, Matrix Qd, Matrix Rv) {
             return KalmanSettings{std::move(Qx), std::move(Qd), std::move(Rv)};
           }),
           py::arg("Qx") = Matrix(), py::arg("Qd") = Matrix(), py::arg("Rv") = Matrix(),
           "Empty matrices mean the defaults 1e-4 I, 1e-2 I, 1e-3 I.")
      .def_readwrite("Qx", &KalmanSettings::Qx)
      .def_readwrite("Qd", &KalmanSettings::Qd)
      .def_readwrite("Rv", &KalmanSettings::Rv);
  py::enum_<EstimatorForm>(m, "EstimatorForm")
      .value("Filter", EstimatorForm::Filter)
      .value("Predictor", EstimatorForm::Predictor);

  py::class_<OffsetFreeEstimator>(m, "OffsetFreeEstimator",
                                  "Steady-state observer of the augmented model (10).")
      .def(py::init<const model::LinearModel&, const DisturbanceModel&, const KalmanSettings&,
                    EstimatorForm>(),
           py::arg("model"), py::arg("disturbance"), py::arg("settings") = KalmanSettings{},
           py::arg("form") = EstimatorForm::Filter, "Steady-state Kalman filter.")
      .def(py::init([](const model::LinearModel& mdl, const DisturbanceModel& d,
                       const Eigen::VectorXcd& poles, EstimatorForm form) {
             return OffsetFreeEstimator(mdl, d, ObserverPoles{poles}, form);
           }),
           py::arg("model"), py::arg("disturbance"), py::arg("poles"),
           py::arg("form") = EstimatorForm::Filter, "Observer by pole placement.")
      .def("update", &OffsetFreeEstimator::update, py::arg("u_prev"), py::arg("y"),
           "Returns Status.Ok, or Status.InvalidInput (estimate unchanged).")
      .def("reset", &OffsetFreeEstimator::reset, py::arg("x"), py::arg("d"))
      .def_property_readonly("x_hat",
                             [](const OffsetFreeEstimator& e) { return Vector(e.x_hat()); })
      .def_property_readonly("d_hat",
                             [](const OffsetFreeEstimator& e) { return Vector(e.d_hat()); })
      .def_property_readonly("innovation", &OffsetFreeEstimator::innovation)
      .def_property_readonly("filter_gain", &OffsetFreeEstimator::filter_gain)
      .def_property_readonly("predictor_gain", &OffsetFreeEstimator::predictor_gain)
      .def_property_readonly("error_eigenvalues", &OffsetFreeEstimator::error_eigenvalues)
      .def_property_readonly("covariance", &OffsetFreeEstimator::covariance)
      .def_property_readonly("form", &OffsetFreeEstimator::form);
}

}  // namespace trackmpc::python
