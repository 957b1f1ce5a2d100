// The closed-loop runner with simple callables (an LTI plant and a linear state feedback).
#include <gtest/gtest.h>

#include "support/alloc_counter.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/sim.hpp"

using namespace trackmpc;

namespace {

// A scalar plant x⁺ = a x + b u, y = x, with state kept in a shared struct.
struct Scalar {
  double a = 0.9, b = 0.5, x = 1.0;
  double offset = 0.0;  // added to the measurement
  sim::PlantFns fns() {
    sim::PlantFns p;
    p.nx = p.nu = p.ny = 1;
    p.state = [this](VectorRef out) { out(0) = x; };
    p.measure = [this](VectorRef y) { y(0) = x + offset; };
    p.step = [this](VectorCRef u) { x = a * x + b * u(0); };
    return p;
  }
};

}  // namespace

TEST(ClosedLoop, RecordsEverySampleInOrder) {
  Scalar plant;
  // Deadbeat to the reference: u = (r − a x)/b gives x(k+1) = r(k).
  sim::ControlFn control = [&](VectorCRef x, VectorCRef d, VectorCRef r, VectorRef u,
                               sim::StepInfo& info) {
    EXPECT_EQ(d.size(), 0);
    u(0) = (r(0) - plant.a * x(0)) / plant.b;
    info.y_artificial(0) = 0.5 * r(0);
    info.cost = 1.0;
    return Status::Optimal;
  };
  sim::ReferenceFn ref = [](double t, VectorRef r) { r(0) = t < 1.0 ? 2.0 : -1.0; };
  sim::ClosedLoop loop(plant.fns(), control, ref);
  int calls = 0;
  const sim::Trace tr = loop.run(20, 0.1, [&](Index done, Index total) {
    EXPECT_EQ(done, ++calls);
    EXPECT_EQ(total, 20);
  });
  ASSERT_EQ(tr.size(), 20);
  EXPECT_EQ(calls, 20);
  EXPECT_DOUBLE_EQ(tr.x(0, 0), 1.0);
  for (Index k = 1; k < 20; ++k) {
    EXPECT_NEAR(tr.time(k), 0.1 * static_cast<double>(k), 1e-15);
    EXPECT_NEAR(tr.x(k, 0), tr.r(k - 1, 0), 1e-12);  // deadbeat
    EXPECT_NEAR(tr.r_a(k, 0), 0.5 * tr.r(k, 0), 1e-15);
  }
  EXPECT_DOUBLE_EQ(tr.r(9, 0), 2.0);
  EXPECT_DOUBLE_EQ(tr.r(10, 0), -1.0);
  EXPECT_EQ(tr.failed_steps(), 0);
  EXPECT_GE(tr.solve_time_max_us(), tr.solve_time_median_us());
}

TEST(ClosedLoop, EstimatorFeedsTheController) {
  Scalar plant;
  plant.offset = 0.3;
  Vector u_seen;
  // A trivial "estimator": x̂ = y − 0.3 (it knows the offset), d̂ = 0.3.
  sim::EstimateFn est = [&](VectorCRef y, VectorCRef u_prev, VectorRef x_hat, VectorRef d_hat) {
    x_hat(0) = y(0) - 0.3;
    d_hat(0) = 0.3;
    EXPECT_EQ(u_prev.size(), 1);
    return Status::Ok;
  };
  int infeasible_at = 5;
  int k = 0;
  sim::ControlFn control = [&](VectorCRef x, VectorCRef d, VectorCRef, VectorRef u,
                               sim::StepInfo&) {
    EXPECT_NEAR(x(0), plant.x, 1e-15);
    EXPECT_DOUBLE_EQ(d(0), 0.3);
    u(0) = -x(0);
    return k++ == infeasible_at ? Status::PrimalInfeasible : Status::Optimal;
  };
  sim::ClosedLoop loop(
      plant.fns(), control, [](double, VectorRef r) { r.setZero(); }, est, 1, 1);
  const sim::Trace tr = loop.run(10, 1.0);
  EXPECT_EQ(tr.failed_steps(), 1);
  EXPECT_EQ(tr.status[5], Status::PrimalInfeasible);
  EXPECT_DOUBLE_EQ(tr.d_hat(3, 0), 0.3);
  EXPECT_NEAR(tr.y(4, 0), tr.x(4, 0) + 0.3, 1e-15);
}

TEST(ClosedLoop, PreallocatedRunDoesNotAllocate) {
  Scalar plant;
  sim::ControlFn control = [](VectorCRef x, VectorCRef, VectorCRef r, VectorRef u, sim::StepInfo&) {
    u(0) = r(0) - x(0);
    return Status::Optimal;
  };
  sim::ClosedLoop loop(plant.fns(), control, [](double, VectorRef r) { r(0) = 1.0; });
  sim::Trace tr(500, 1, 1, 1);
  loop.run(10, 1.0, tr);  // warm-up
  test::AllocationCounter counter;
  loop.run(500, 1.0, tr);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(tr.size(), 500);
}

TEST(ClosedLoop, BadArguments) {
  Scalar plant;
  sim::ControlFn control = [](VectorCRef, VectorCRef, VectorCRef, VectorRef u, sim::StepInfo&) {
    u.setZero();
    return Status::Ok;
  };
  sim::ReferenceFn ref = [](double, VectorRef r) { r.setZero(); };
  EXPECT_THROW(sim::ClosedLoop(plant.fns(), nullptr, ref), InvalidArgument);
  EXPECT_THROW(sim::ClosedLoop(plant.fns(), control, nullptr), InvalidArgument);
  sim::PlantFns broken = plant.fns();
  broken.step = nullptr;
  EXPECT_THROW(sim::ClosedLoop(broken, control, ref), InvalidArgument);
  EXPECT_THROW(sim::ClosedLoop(plant.fns(), control, ref, {}, 1, 0), InvalidArgument);
  sim::ClosedLoop loop(plant.fns(), control, ref);
  EXPECT_THROW(loop.run(0, 1.0), InvalidArgument);
  EXPECT_THROW(loop.run(5, 0.0), InvalidArgument);
  sim::Trace small(3, 1, 1, 1);
  EXPECT_THROW(loop.run(5, 1.0, small), InvalidArgument);
  sim::Trace wrong(10, 2, 1, 1);
  EXPECT_THROW(loop.run(5, 1.0, wrong), InvalidArgument);
  EXPECT_THROW(sim::Trace(-1, 1, 1, 1), InvalidArgument);
}
