#include "trackmpc/estimation/disturbance_model.hpp"

#include <algorithm>
#include <sstream>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/model/structure.hpp"

namespace trackmpc::estimation {

DisturbanceModel output_disturbance(const model::LinearModel& model) {
  return {Matrix::Zero(model.n(), model.p()), Matrix::Identity(model.p(), model.p())};
}

DisturbanceModel input_disturbance(const model::LinearModel& model,
                                   std::vector<Index> input_columns) {
  if (input_columns.empty()) {
    throw InvalidArgument("input_columns", "expected at least one input index, got none");
  }
  std::vector<Index> sorted = input_columns;
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
    throw InvalidArgument("input_columns", "expected distinct input indices, got a duplicate");
  }
  DisturbanceModel dm{Matrix(model.n(), Index(input_columns.size())),
                      Matrix::Zero(model.p(), Index(input_columns.size()))};
  for (std::size_t j = 0; j < input_columns.size(); ++j) {
    const Index c = input_columns[j];
    if (c < 0 || c >= model.m()) {
      throw InvalidArgument(
          "input_columns",
          "expected indices in [0, " + std::to_string(model.m()) + "), got " + std::to_string(c));
    }
    dm.Bd.col(Index(j)) = model.B().col(c);
  }
  return dm;
}

namespace {

void check_disturbance_shapes(const model::LinearModel& model, const DisturbanceModel& dm) {
  const Index nd = dm.Bd.cols();
  if (nd == 0) {
    throw DimensionError("disturbance.Bd", "expected an " + std::to_string(model.n()) +
                                               "xnd matrix with nd >= 1, got " +
                                               shape_string(dm.Bd.rows(), dm.Bd.cols()));
  }
  check_shape(dm.Bd, model.n(), nd, "disturbance.Bd");
  check_shape(dm.Dd, model.p(), nd, "disturbance.Dd");
  check_finite(dm.Bd, "disturbance.Bd");
  check_finite(dm.Dd, "disturbance.Dd");
}

Index disturbance_rank(const model::LinearModel& model, const DisturbanceModel& dm) {
  const Index n = model.n(), p = model.p(), nd = dm.nd();
  Matrix M(n + p, n + nd);
  M << model.A() - Matrix::Identity(n, n), dm.Bd, model.C(), dm.Dd;
  return model::numerical_rank(M);
}

// A concrete alternative for the error message: the first set of nd input columns whose
// input-disturbance model passes the rank test (lexicographic search, capped).
std::string suggestion(const model::LinearModel& model, Index nd) {
  const Index m = model.m();
  if (nd > m) return "";
  std::vector<Index> cols(static_cast<std::size_t>(nd));
  for (Index i = 0; i < nd; ++i) cols[std::size_t(i)] = i;
  for (int tries = 0; tries < 500; ++tries) {
    const DisturbanceModel dm = input_disturbance(model, cols);
    if (disturbance_rank(model, dm) == model.n() + nd) {
      std::ostringstream os;
      os << "input_disturbance(model, {";
      for (std::size_t i = 0; i < cols.size(); ++i) os << (i ? ", " : "") << cols[i];
      os << "})";
      return os.str();
    }
    // next combination of nd out of m
    Index i = nd - 1;
    while (i >= 0 && cols[std::size_t(i)] == m - nd + i) --i;
    if (i < 0) break;
    ++cols[std::size_t(i)];
    for (Index j = i + 1; j < nd; ++j) cols[std::size_t(j)] = cols[std::size_t(j - 1)] + 1;
  }
  return "";
}

}  // namespace

AugmentedModel augment(const model::LinearModel& model, const DisturbanceModel& dm) {
  check_disturbance_shapes(model, dm);
  const Index n = model.n(), m = model.m(), p = model.p(), nd = dm.nd();
  AugmentedModel a;
  a.A = Matrix::Zero(n + nd, n + nd);
  a.A.topLeftCorner(n, n) = model.A();
  a.A.topRightCorner(n, nd) = dm.Bd;
  a.A.bottomRightCorner(nd, nd).setIdentity();
  a.B = Matrix::Zero(n + nd, m);
  a.B.topRows(n) = model.B();
  a.C = Matrix(p, n + nd);
  a.C << model.C(), dm.Dd;
  return a;
}

void check_detectable(const model::LinearModel& model, const DisturbanceModel& dm) {
  check_disturbance_shapes(model, dm);
  const Index n = model.n(), p = model.p(), nd = dm.nd();
  if (nd > p) {
    throw InvalidArgument("disturbance",
                          "n_d = " + std::to_string(nd) +
                              " disturbances exceed the p = " + std::to_string(p) +
                              " measured outputs, so (Ã, C̃) cannot be detectable "
                              "(condition n_d <= p, theory.md D); use at most p disturbances, "
                              "usually n_d = p");
  }
  if (!model::is_detectable(model.A(), model.C())) {
    std::ostringstream os;
    const Eigen::VectorXcd modes = model::unobservable_modes(model.A(), model.C());
    os << "(A, C) is not detectable (unobservable mode(s) with |λ| >= 1:";
    for (Index i = 0; i < modes.size(); ++i) {
      if (std::abs(modes[i]) >= 1.0 - 1e-9) os << " " << modes[i];
    }
    os << "), so no disturbance model can make (Ã, C̃) detectable; measure more outputs";
    throw InvalidArgument("model", os.str());
  }
  const Index r = disturbance_rank(model, dm);
  if (r != n + nd) {
    std::ostringstream os;
    os << "rank [[A - I, Bd], [C, Dd]] = " << r << " < n + n_d = " << n + nd
       << ": the disturbance cannot be told apart from a steady state offset of x (an "
          "integrating mode of A in the disturbance's direction), so (Ã, C̃) is not "
          "detectable (Pannocchia & Rawlings 2003; theory.md D).";
    const std::string alt = suggestion(model, nd);
    if (!alt.empty()) {
      os << " Use " << alt << " instead (it passes this test)";
    } else {
      os << " Choose Bd, Dd so that the rank condition holds (e.g. input disturbances "
            "B_d = B[:, cols], D_d = 0)";
    }
    throw InvalidArgument("disturbance", os.str());
  }
}

}  // namespace trackmpc::estimation
