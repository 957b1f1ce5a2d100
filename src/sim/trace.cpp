#include "trackmpc/sim/trace.hpp"

#include <algorithm>
#include <limits>

#include "trackmpc/core/error.hpp"

namespace trackmpc::sim {

Trace::Trace(Index capacity, Index nx, Index nu, Index ny, Index nx_hat, Index nd, Index nx_s,
             Index nr) {
  if (nx_s < 0) nx_s = nx_hat > 0 ? nx_hat : nx;
  if (nr < 0) nr = ny;
  if (capacity < 0 || nx < 0 || nu < 0 || ny < 0 || nx_hat < 0 || nd < 0) {
    throw InvalidArgument("Trace", "expected non-negative sizes");
  }
  time = Vector::Zero(capacity);
  x = RowMatrix::Zero(capacity, nx);
  u = RowMatrix::Zero(capacity, nu);
  y = RowMatrix::Zero(capacity, ny);
  r = RowMatrix::Zero(capacity, nr);
  r_a = RowMatrix::Zero(capacity, nr);
  x_s = RowMatrix::Zero(capacity, nx_s);
  x_end = Vector::Zero(nx);
  fallback.assign(static_cast<std::size_t>(capacity), mpc::Fallback::None);
  iterations.assign(static_cast<std::size_t>(capacity), 0);
  x_hat = RowMatrix::Zero(capacity, nx_hat);
  d_hat = RowMatrix::Zero(capacity, nd);
  status.assign(static_cast<std::size_t>(capacity), Status::NotSetUp);
  cost = Vector::Constant(capacity, std::numeric_limits<double>::quiet_NaN());
  solve_time_us = Vector::Zero(capacity);
}

Index Trace::failed_steps() const {
  Index n = 0;
  for (Index k = 0; k < rows; ++k) n += is_success(status[static_cast<std::size_t>(k)]) ? 0 : 1;
  return n;
}

double Trace::solve_time_median_us() const {
  if (rows == 0) return 0.0;
  std::vector<double> t(solve_time_us.data(), solve_time_us.data() + rows);
  const std::size_t mid = t.size() / 2;
  std::nth_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(mid), t.end());
  double m = t[mid];
  if (t.size() % 2 == 0) {
    m = 0.5 * (m + *std::max_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return m;
}

double Trace::solve_time_max_us() const {
  return rows == 0 ? 0.0 : solve_time_us.head(rows).maxCoeff();
}

}  // namespace trackmpc::sim
