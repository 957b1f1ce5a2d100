#include "trackmpc/mpc/steady_state.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <sstream>

#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"

namespace trackmpc::mpc {
namespace {
Index rank_of(const Eigen::JacobiSVD<Matrix>& svd, double tol) {
  const auto& s = svd.singularValues();
  if (s.size() == 0) return 0;
  const double cut = tol * std::max(1.0, s(0));
  Index r = 0;
  for (Index i = 0; i < s.size(); ++i) r += s(i) > cut ? 1 : 0;
  return r;
}
}  // namespace

SteadyStateParametrisation::SteadyStateParametrisation(const model::LinearModel& model,
                                                       const estimation::DisturbanceModel& dist,
                                                       double tol)
    : n_(model.n()), m_(model.m()), p_(model.p()) {
  const Matrix& A = model.A();
  const Matrix& B = model.B();
  Matrix CD(p_, n_ + m_);
  CD << model.C(), (model.D().size() ? model.D() : Matrix::Zero(p_, m_));
  Matrix E(n_, n_ + m_);
  E << A - Matrix::Identity(n_, n_), B;

  // Theory A.1: the right singular vectors of zero singular values span ker[A−I, B].
  Eigen::JacobiSVD<Matrix> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  rank_dyn_ = rank_of(svd, tol);
  const Index nt = n_ + m_ - rank_dyn_;
  M_theta_ = svd.matrixV().rightCols(nt);
  M_x_ = M_theta_.topRows(n_);
  M_u_ = M_theta_.bottomRows(m_);
  N_theta_ = CD * M_theta_;

  // Disturbance: minimum-norm steady state of [A−I, B] z = −B_d d per unit d (eq. (11a)).
  const Index nd = dist.Bd.cols();
  if (nd > 0) {
    check_shape(dist.Bd, n_, nd, "disturbance.Bd");
    check_shape(dist.Dd, p_, nd, "disturbance.Dd");
    check_finite(dist.Bd, "disturbance.Bd");
    check_finite(dist.Dd, "disturbance.Dd");
    G_d_ = -svd.solve(dist.Bd);
    const double res = (E * G_d_ + dist.Bd).cwiseAbs().maxCoeff();
    if (res > 1e-8 * std::max(1.0, dist.Bd.cwiseAbs().maxCoeff())) {
      throw InvalidArgument("disturbance.Bd",
                            "a constant disturbance B_d d must admit a steady state (B_d d in the "
                            "range of [A−I, B]); the residual of [A−I, B] z = −B_d is " +
                                std::to_string(res));
    }
    N_d_ = CD * G_d_ + dist.Dd;
  } else {
    G_d_ = Matrix::Zero(n_ + m_, 0);
    N_d_ = Matrix::Zero(p_, 0);
  }
  G_x_ = G_d_.topRows(n_);
  G_u_ = G_d_.bottomRows(m_);

  // Theory C: rank[I−A, −B; C, D] = rank[A−I, B] + rank(N_θ); every y_s is reachable iff
  // N_θ has full row rank. The left null space of N_θ names the pinned output combinations.
  Eigen::JacobiSVD<Matrix> svd_n(N_theta_, Eigen::ComputeFullU);
  const Index rank_n = nt > 0 ? rank_of(svd_n, tol) : 0;
  rank_ss_ = rank_dyn_ + rank_n;
  std::ostringstream os;
  os << "rank[I-A, -B; C, D] = " << rank_ss_ << " (n + p = " << n_ + p_ << ")";
  if (rank_n < p_) {
    const Matrix W =
        nt > 0 ? Matrix(svd_n.matrixU().rightCols(p_ - rank_n)) : Matrix(Matrix::Identity(p_, p_));
    for (Index i = 0; i < p_; ++i) {
      if (W.row(i).cwiseAbs().maxCoeff() > 1e-8) unreachable_.push_back(i);
    }
    os << ": not every output value has a steady state; outputs";
    for (Index i : unreachable_) os << " y[" << i << "]";
    os << " cannot be set independently (" << p_ - rank_n
       << " combination(s) of them are fixed at every steady state)";
  } else {
    os << ": every output value has a steady state";
  }
  message_ = os.str();
}

Vector SteadyStateParametrisation::theta_of(const Vector& x_s, const Vector& u_s) const {
  check_size(x_s, n_, "x_s");
  check_size(u_s, m_, "u_s");
  return M_x_.transpose() * x_s + M_u_.transpose() * u_s;
}

}  // namespace trackmpc::mpc
