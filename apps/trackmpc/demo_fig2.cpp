// Demo "fig2": the seed's Fig. 2 (theory.md B.3, B.5). The MPC for tracking (8) of the double
// integrator, N = 3: its feasible set X_3^t against X_3(r1), X_3(r2), the admissible steady
// states Proj_x Z_s and Proj_x Γ, the closed loop from x0 with r = 4.5 for k <= 30 and −2
// afterwards (Fig. 2a), and the time series of r, y and the artificial reference r^a (Fig. 2b).
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <vector>

#include "demo_mpc_common.hpp"
#include "demos.hpp"
#include "trackmpc/io/write.hpp"

namespace {

using namespace trackmpc;
using namespace trackmpc::mpc;
using namespace trackmpc::apps::mpc_demo;

int run_fig2(const std::filesystem::path& dir, std::ostream& out) {
  const model::LinearModel mdl = double_integrator();
  const Constraints Z = seed_constraints();
  const Vector x0 = vec2(2.91, -1.83);
  const double r1 = -2.0, r2 = 4.5;
  MpcForTrackingSettings s;  // N = 3, Q = R = I, LQR K/P, λ = 0.99, T = 100 P, Γ
  MpcForTracking mft(mdl, Z, s);
  TrackingMpcSettings s3;
  s3.horizon = 3;
  TrackingMpc mpc3(mdl, Z, s3);

  const sets::Polygon Xt = mft.feasible_set();
  const sets::Polygon X3r1 = mpc3.feasible_set(vec1(r1));
  const sets::Polygon X3r2 = mpc3.feasible_set(vec1(r2));
  const sets::Polygon Zs = mft.steady_state_projection();
  const sets::Polygon Gx = mft.terminal_projection();
  const bool contains = X3r1.to_polyhedron().is_subset_of(Xt.to_polyhedron(), 1e-6) &&
                        X3r2.to_polyhedron().is_subset_of(Xt.to_polyhedron(), 1e-6);

  const Index steps = 70, k_switch = 31;  // r(k) = r2 for k <= 30, r1 afterwards
  const Reference schedule =
      Reference::piecewise({0.0, static_cast<double>(k_switch)}, {vec1(r2), vec1(r1)});
  const sim::Trace loop = nominal_closed_loop(mft, mdl, x0, schedule, steps);
  const Index failures = loop.failed_steps();
  double max_x = 0.0, max_u = 0.0, worst_increase = -1e300;
  for (Index k = 0; k < steps; ++k) {
    max_x = std::max(max_x, loop.x.row(k).cwiseAbs().maxCoeff());
    max_u = std::max(max_u, loop.u.row(k).cwiseAbs().maxCoeff());
  }
  const double median_us = loop.solve_time_median_us(), worst_us = loop.solve_time_max_us();
  // V* non-increasing while r is constant (by at least the stage cost; checked in the tests).
  for (Index k = 1; k < steps; ++k) {
    if (k != k_switch) worst_increase = std::max(worst_increase, loop.cost(k) - loop.cost(k - 1));
  }

  std::ostringstream csv;  // written atomically with the summary
  csv << std::setprecision(12) << "k,r,y,r_a,x1,x2,u1,u2,xs1,xs2,cost,solve_us,status\n";
  for (Index k = 0; k < steps; ++k) {
    csv << k << "," << loop.r(k, 0) << "," << loop.y(k, 0) << "," << loop.r_a(k, 0) << ","
        << loop.x(k, 0) << "," << loop.x(k, 1) << "," << loop.u(k, 0) << "," << loop.u(k, 1) << ","
        << loop.x_s(k, 0) << "," << loop.x_s(k, 1) << "," << loop.cost(k) << ","
        << loop.solve_time_us(k) << ","
        << trackmpc::to_string(loop.status[static_cast<std::size_t>(k)]) << "\n";
  }
  const Vector xf = loop.x_end;
  nlohmann::json summary = {
      {"kind", "fig2"},
      {"title", "MPC for tracking (8) of the double integrator, N = 3 (seed Fig. 2)"},
      {"x0", vector_json(x0)},
      {"r1", r1},
      {"r2", r2},
      {"switch_step", k_switch},
      {"sets",
       {{"X_3^t", polygon_json(Xt)},
        {"X_3(r1)", polygon_json(X3r1)},
        {"X_3(r2)", polygon_json(X3r2)},
        {"Proj_x Z_s", polygon_json(Zs)},
        {"Proj_x Gamma", polygon_json(Gx)}}},
      {"gamma",
       {{"gilbert_tan_iterations", mft.invariant_set().iterations},
        {"facets", mft.invariant_set().gamma.num_constraints()}}},
      {"trajectory", trajectory_json(loop)},
      {"facts",
       {{"feasible_every_step", failures == 0},
        {"max_abs_x", max_x},
        {"max_abs_u", max_u},
        {"final_state", vector_json(xf)},
        {"r_a_at_0", loop.r_a(0, 0)},
        {"X3t_contains_X3_r1_and_X3_r2", contains},
        {"largest_cost_change_while_r_constant", worst_increase},
        {"control_median_us", median_us},
        {"control_worst_us", worst_us}}},
      {"weights", "Q = R = I, LQR K and P, lambda = 0.99, T = 100 P (theory.md B.2)"},
      {"files", {"timeseries.csv"}}};
  io::write_text_atomic(dir / "timeseries.csv", csv.str());
  io::write_text_atomic(dir / "summary.json", summary.dump(2) + "\n");
  out << "  Gamma: " << mft.invariant_set().iterations << " Gilbert-Tan steps, "
      << mft.invariant_set().gamma.num_constraints() << " facets; X_3^t contains X_3(r1) and "
      << "X_3(r2): " << (contains ? "yes" : "no") << "\n"
      << "  closed loop (r = 4.5 for k <= 30, -2 after): " << failures
      << " infeasible steps, max |x| " << max_x << ", max |u| " << max_u << "\n"
      << "  r^a(0) = " << loop.r_a(0, 0) << ", final state (" << xf(0) << ", " << xf(1) << ")\n"
      << "  control(): median " << median_us << " us, worst " << worst_us << " us\n";
  const bool ok = failures == 0 && contains && max_u <= 0.3 + 1e-9 && max_x <= 5 + 1e-9 &&
                  loop.r_a(0, 0) < 0.0 && std::abs(xf(0) + 2.0) < 1e-4 && std::abs(xf(1)) < 1e-4 &&
                  worst_increase <= 1e-9;
  return ok ? 0 : 1;
}

}  // namespace

TRACKMPC_REGISTER_DEMO("fig2",
                       "seed Fig. 2: MPC for tracking (8), its feasible set X_3^t and the closed "
                       "loop with r = 4.5 then -2, with the artificial reference",
                       11, run_fig2);
