// The multicopter flight stack (sim/flight.hpp, docs/flight.md): per-step cost of the outer
// loop's real-time parts and the simulation speed of the plant.
//
//   outer step   = estimator update + MPC control() (N = 20, preview of the plan) on the states
//                  of a flown figure-eight (the nominal one of the quadrotor demo), replayed
//                  `reps` times from a reset controller and estimator; per sample the median
//                  over the repetitions, then the median and the worst sample are printed (as
//                  in ../shared/bench/README.md)
//                  (and the estimator update alone); `bench_flight REPS variants` also times
//                  the terminal ingredients of docs/flight.md (λ, a faster terminal law, the
//                  terminal equality), each with its QP size
//   inner step   = AttitudeController::control + Mixer::allocate (500 Hz), median and worst
//   plant        = MulticopterPlant::step at 500 Hz with RK4 at 1 ms: simulated s per wall s
// Timed with steady_clock around the calls. Not a peer comparison (no peer flies this stack).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "trackmpc/multicopter/courses.hpp"
#include "trackmpc/sim/flight.hpp"
#include "trackmpc/sim/flight_reference.hpp"

using namespace trackmpc;
using Clock = std::chrono::steady_clock;

namespace {

double us(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Recorded {
  std::vector<Vector> y, u_prev;  // the estimator's inputs per sample
  std::vector<Matrix> window;     // the MPC's reference windows
};

// Flies the figure-eight once and records what the estimator and the MPC were given.
Recorded record(const multicopter::Airframe& air, sim::FlightStack& stack) {
  const Matrix w = multicopter::figure_eight(Vector3(0.0, 0.0, 1.5), 3.0, 1.5);
  const auto plan = multicopter::minimum_snap_plan(w, stack.design.limits);
  sim::FlightSettings fs;
  fs.duration = plan.trajectory.total_duration() + 1.0;
  fs.start = w.col(0);
  const mpc::Reference ref = sim::flat_reference(plan.trajectory, 0.02, fs.duration);
  sim::Flight f(air, stack, ref, fs);
  f.run();
  Recorded rec;
  const sim::Trace& tr = f.trace();
  const Index N = stack.controller->preview();
  for (Index k = 0; k < tr.size(); ++k) {
    rec.y.push_back(tr.y.row(k).transpose());
    rec.u_prev.push_back(k > 0 ? Vector(tr.u.row(k - 1).transpose()) : Vector::Zero(3));
    Matrix win(9, N + 1);
    ref.window(tr.time(k), 0.02, win);
    rec.window.push_back(win);
  }
  return rec;
}

struct Variant {
  const char* name;
  sim::FlightControllerSettings settings;
};

void outer_step(const multicopter::Airframe& air, const Variant& v, int reps) {
  sim::FlightStack stack = sim::make_flight_stack(air, v.settings);
  const Recorded rec = record(air, stack);
  const std::size_t K = rec.y.size();
  std::vector<std::vector<double>> per_sample(K), per_sample_est(K);
  int failed = 0;
  for (int rep = 0; rep < reps; ++rep) {
    stack.controller->reset();
    Vector x0 = Vector::Zero(9);
    x0.head<3>() = rec.y[0].head<3>();
    stack.estimator->reset(x0, Vector::Zero(3));
    for (std::size_t k = 0; k < K; ++k) {
      const auto t0 = Clock::now();
      stack.estimator->update(rec.u_prev[k], rec.y[k]);
      const auto t_est = Clock::now();
      const mpc::ControlResult& r = stack.controller->control(
          stack.estimator->x_hat(), rec.window[k], stack.estimator->d_hat());
      const auto t1 = Clock::now();
      if (!is_success(r.status)) ++failed;
      per_sample[k].push_back(us(t0, t1));
      per_sample_est[k].push_back(us(t0, t_est));
    }
  }
  std::vector<double> med, med_est;
  for (auto& s : per_sample) med.push_back(median(s));
  for (auto& s : per_sample_est) med_est.push_back(median(s));
  const auto& mft = dynamic_cast<const mpc::MpcForTracking&>(*stack.controller);
  std::printf(
      "outer step [%s] (estimator + MPC for tracking, N = %ld, preview): median %.1f us "
      "(estimator %.1f us), worst %.1f us over %zu samples x %d reps; QP %ld variables, %ld rows "
      "(%s coordinates); %d failed\n",
      v.name, static_cast<long>(v.settings.horizon), median(med), median(med_est),
      *std::max_element(med.begin(), med.end()), K, reps, static_cast<long>(mft.qp_variables()),
      static_cast<long>(mft.qp_constraints()), mpc::to_string(mft.qp_coordinates()), failed);
}

void inner_step(const multicopter::Airframe& air) {
  const multicopter::AttitudeController att(air);
  const multicopter::Mixer mix(air);
  multicopter::AttitudeReference ref;
  multicopter::AttitudeCommand cmd;
  multicopter::Vector4 rotors;
  std::vector<double> t;
  const Matrix3 R = Eigen::AngleAxisd(0.2, Vector3(1, 1, 0).normalized()).toRotationMatrix();
  for (int i = 0; i < 20000; ++i) {
    ref.acceleration = Vector3(2.0 * std::sin(1e-3 * i), 1.0, 0.5);
    ref.jerk = Vector3(1.0, -0.5, 0.2);
    const auto t0 = Clock::now();
    att.control(ref, R, Vector3(0.1, -0.2, 0.05), cmd);
    mix.allocate(cmd.thrust, cmd.torque, rotors);
    t.push_back(us(t0, Clock::now()));
  }
  std::printf("inner step (attitude control + mixer): median %.3f us, worst %.3f us\n", median(t),
              *std::max_element(t.begin(), t.end()));
}

void plant_speed(const multicopter::Airframe& air) {
  sim::MulticopterPlant plant(air, sim::FlightSettings::default_vehicle());
  const multicopter::Vector4 u = plant.hover_thrusts() * 1.01;
  const int steps = 50000;  // 100 s at 500 Hz
  const auto t0 = Clock::now();
  for (int i = 0; i < steps; ++i) plant.step(u);
  const double wall = us(t0, Clock::now()) * 1e-6;
  std::printf("plant: %.0f simulated s per wall s (500 Hz, RK4 at 1 ms)\n",
              steps * plant.sample_time() / wall);
}

}  // namespace

int bench_main(int argc, char** argv) {
  CLI::App app{"The multicopter flight stack's outer step", "bench_flight"};
  int reps = 5;
  std::string mode;
  trackmpc::bench::add_count(app, "repetitions", reps, "repetitions per flight");
  app.add_option("mode", mode, "variants: also time the controller variants")
      ->check(CLI::IsMember({"variants"}));
  CLI11_PARSE(app, argc, argv);
  // "variants": also the terminal ingredients of docs/flight.md ("Terminal ingredients").
  const bool variants = mode == "variants";
  const multicopter::Airframe air = multicopter::Airframe::quadrotor_1kg();
  std::printf("multicopter flight stack (RotorS Pelican preset, 50 Hz outer loop)\n");
  sim::FlightControllerSettings cs;
  outer_step(air, {"default", cs}, reps);
  sim::FlightControllerSettings n10 = cs;
  n10.horizon = 10;
  outer_step(air, {"default", n10}, reps);
  if (variants) {
    sim::FlightControllerSettings v = cs;
    v.translational.terminal_cone_facets = 0;  // Γ of Z itself
    v.lambda = 0.99;
    outer_step(air, {"Gamma of Z, lambda 0.99", v}, reps);
    v.lambda = 0.7;
    outer_step(air, {"Gamma of Z, lambda 0.7", v}, reps);
    v = cs;
    v.terminal_state_weight = Vector3(1000.0, 10.0, 0.1);
    v.terminal_input_weight = 0.01;
    outer_step(air, {"terminal LQR (1000, 10, 0.1)", v}, reps);
    v = cs;
    v.terminal = mpc::TerminalKind::Equality;
    outer_step(air, {"terminal equality", v}, reps);
  }
  inner_step(air);
  plant_speed(air);
  return 0;
}

int main(int argc, char** argv) {
  return trackmpc::bench::run_reporting_errors("bench_flight", bench_main, argc, argv);
}
