// Demo "offset_free_mpc": offset-free tracking (seed eqs. (10)–(11), theory.md D) on the seed's
// double integrator. The plant has 10 % less input gain than the model and an unmeasured
// constant disturbance on its first input from t = 20; the reference steps from 2 to −1.5 at
// t = 120. Two loops run on identical plants:
//   * with the disturbance model B_d = B[:,0] (the output disturbance is rejected by the rank
//     test), the offset-free Kalman estimator and the corrected MPC for tracking (8)+(11);
//   * without: the nominal MPC for tracking fed the true state.
// Both run in sim::ClosedLoop (the first with the estimator). Writes offset_free.csv (t, r, y, d̂
// and u of both loops, the true disturbance) and prints the final offsets.
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "demos.hpp"
#include "trackmpc/core.hpp"
#include "trackmpc/estimation.hpp"
#include "trackmpc/io/write.hpp"
#include "trackmpc/model.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/sim/closed_loop.hpp"
#include "trackmpc/sim/plant.hpp"
#include "trackmpc/sim/trace.hpp"

namespace {

using namespace trackmpc;

int run_offset_free(const std::filesystem::path& dir, std::ostream& out) {
  Matrix A(2, 2), B(2, 2), C(1, 2);
  A << 1, 1, 0, 1;
  B << 0, 0.5, 1, 0.5;
  C << 1, 0;
  const model::LinearModel m(A, B, C);
  const mpc::Constraints Z = mpc::Constraints::symmetric_box(2, 5.0, 2, 0.3);
  const double w = 0.03, gain = 0.9;
  const Index w_start = 20, r_switch = 120, steps = 250;
  auto make_plant = [&] {
    sim::LtiPlant plant(model::LinearModel(A, gain * B, C));
    plant.add_disturbance(sim::DisturbanceSignal::step(Vector::Constant(1, w), w_start),
                          gain * B.col(0));
    return plant;
  };

  // Why not the seed's default output disturbance: record the rank test's verdict.
  std::string rejected;
  try {
    estimation::check_detectable(m, estimation::output_disturbance(m));
  } catch (const InvalidArgument& e) {
    rejected = e.what();
  }
  // One disturbance model for the estimator and the controller; |d| <= 0.1 bounds the terminal set.
  estimation::DisturbanceModel dm = estimation::input_disturbance(m, {0});
  dm.d_max = Vector::Constant(1, 0.1);
  estimation::check_detectable(m, dm);
  estimation::OffsetFreeEstimator est(m, dm);
  mpc::MpcForTracking with(m, Z, {}, dm);
  mpc::MpcForTracking without(m, Z);

  // Both loops read the same reference r(t) = 2 for t < 120, -1.5 afterwards.
  const mpc::Reference reference =
      mpc::Reference::piecewise({0.0, double(r_switch) * m.sample_time()},
                                {Vector::Constant(1, 2.0), Vector::Constant(1, -1.5)});
  sim::ClosedLoopSettings settings;
  settings.steps = steps;
  settings.sample_time = m.sample_time();
  sim::LtiPlant p1 = make_plant(), p2 = make_plant();
  sim::ClosedLoop loop_with(p1, with, reference, settings, &est);
  sim::ClosedLoop loop_without(p2, without, reference, settings);
  const sim::Trace& a = loop_with.run();
  const sim::Trace& b = loop_without.run();
  const Index failures = a.failed_steps() + b.failed_steps();

  std::ostringstream csv;  // written atomically with the summary
  csv << std::setprecision(12);
  csv << "t,r,y_with,y_without,dhat,d_true,ra_with,ra_without,u1_with,u2_with,u1_without,"
         "u2_without,status_with,status_without\n";
  for (Index k = 0; k < steps; ++k) {
    const auto i = static_cast<std::size_t>(k);
    // The disturbance the model sees: B_d d = B_p[:,0] w and the gain error (B_p − B) u
    // together; d_true is the disturbance part alone (in the model's input units).
    const double d_true = k >= w_start ? gain * w : 0.0;
    csv << a.time(k) << "," << a.r(k, 0) << "," << a.y(k, 0) << "," << b.y(k, 0) << ","
        << a.d_hat(k, 0) << "," << d_true << "," << a.r_a(k, 0) << "," << b.r_a(k, 0) << ","
        << a.u(k, 0) << "," << a.u(k, 1) << "," << b.u(k, 0) << "," << b.u(k, 1) << ","
        << to_string(a.status[i]) << "," << to_string(b.status[i]) << "\n";
  }
  const double r_end = a.r(steps - 1, 0), y1 = a.y(steps - 1, 0), y2 = b.y(steps - 1, 0);
  const double off_with = std::abs(y1 - r_end), off_without = std::abs(y2 - r_end);
  nlohmann::json summary = {
      {"kind", "offset_free_mpc"},
      {"description",
       "seed double integrator, plant input gain 0.9x, unmeasured input disturbance 0.03 on u1 "
       "from t=20, reference 2 -> -1.5 at t=120; MPC for tracking with and without the "
       "disturbance model B_d = B[:,0]"},
      {"offset_with", off_with},
      {"offset_without", off_without},
      {"final_dhat", est.d_hat()[0]},
      {"failed_steps", failures},
      {"output_disturbance_rejected", rejected},
      {"files", {"offset_free.csv"}}};
  io::write_text_atomic(dir / "offset_free.csv", csv.str());
  io::write_text_atomic(dir / "summary.json", summary.dump(2) + "\n");
  out << "offset_free_mpc: final |y - r| with disturbance model " << std::scientific
      << std::setprecision(2) << off_with << ", without " << off_without << "\n";
  out << "offset_free_mpc: output disturbance model rejected by the rank test (" << rejected.size()
      << "-character message in summary.json)\n";
  return failures == 0 && off_with < 1e-6 && off_without > 1e-3 ? 0 : 1;
}

}  // namespace

TRACKMPC_REGISTER_DEMO("offset_free_mpc",
                       "offset-free MPC for tracking under plant mismatch and a constant "
                       "unmeasured disturbance, with and without a disturbance model",
                       41, run_offset_free);
