// Demo "fig1": the seed's Fig. 1 (theory.md B.3, B.4). The standard tracking MPC (6) of the
// double integrator with the LQR terminal set: the terminal regions X_f(r1), X_f(r2), the
// disjoint feasible sets X_3(r1), X_3(r2), the larger X_10(r2), x0 on the boundary of X_3(r1),
// the closed loop to r1, the failure when r switches to r2 and the N = 10 redesign.
#include <iomanip>
#include <ostream>
#include <sstream>
#include <string>
#include <utility>

#include "demo_mpc_common.hpp"
#include "demos.hpp"
#include "trackmpc/io/write.hpp"
#include "trackmpc/model/riccati.hpp"

namespace {

using namespace trackmpc;
using namespace trackmpc::mpc;
using namespace trackmpc::apps::mpc_demo;

constexpr double kR1 = -2.0, kR2 = 4.5;
constexpr Index kSteps = 40, kSwitchStep = 10;

// The feasible-set geometry of Fig. 1 and the facts about x0 it shows.
struct Fig1Sets {
  sets::Polygon Xf1, Xf2, X3r1, X3r2, X10r2;
  bool in31, in32, disjoint;
  int smallest;
};

// The closed loops: κ_3(·, r1) from x0, the switch to r2 and the N = 10 redesign.
struct Fig1Loops {
  sim::Trace loop;
  Index loop_failures;
  Vector loop_final;
  Status switch_status;
  Fallback switch_fallback;
  bool switch_infeasible;
  sim::Trace red;
  Index red_failures;
  Vector red_final;
};

Fig1Sets compute_sets(const model::LinearModel& mdl, const Constraints& Z, TrackingMpc& mpc3,
                      TrackingMpc& mpc10, const Vector& x0) {
  const double r1 = kR1, r2 = kR2;
  const sets::Polygon Xf1(mpc3.terminal_set(vec1(r1)).vertices_2d());
  const sets::Polygon Xf2(mpc3.terminal_set(vec1(r2)).vertices_2d());
  const sets::Polygon X3r1 = mpc3.feasible_set(vec1(r1));
  const sets::Polygon X3r2 = mpc3.feasible_set(vec1(r2));
  const sets::Polygon X10r2 = mpc10.feasible_set(vec1(r2));
  const bool in31 = mpc3.is_feasible(x0, vec1(r1));
  const bool in32 = mpc3.is_feasible(x0, vec1(r2));
  const bool disjoint = X3r1.to_polyhedron().intersect(X3r2.to_polyhedron()).is_empty();
  int smallest = -1;
  for (Index N = 1; N <= 15 && smallest < 0; ++N) {
    TrackingMpcSettings s;
    s.horizon = N;
    if (TrackingMpc(mdl, Z, s).is_feasible(x0, vec1(r2))) smallest = static_cast<int>(N);
  }
  return Fig1Sets{Xf1, Xf2, X3r1, X3r2, X10r2, in31, in32, disjoint, smallest};
}

Fig1Loops run_loops(const model::LinearModel& mdl, const Constraints& Z,
                    const TrackingMpcSettings& s3, TrackingMpc& mpc3, const Vector& x0) {
  const double r1 = kR1, r2 = kR2;
  // Closed loop of κ_3(·, r1) from x0, and the switch to r2 at k1 = 10 (infeasible: fallback).
  const Index steps = kSteps, k1 = kSwitchStep;
  sim::Trace loop = nominal_closed_loop(mpc3, mdl, x0, Reference::constant(vec1(r1)), steps);
  const Index loop_failures = loop.failed_steps();
  const Vector loop_final = loop.x_end;
  TrackingMpc probe(mdl, Z, s3);
  const TrackingMpcResult& sw = probe.control(trajectory_state(loop, k1), vec1(r2));
  const bool switch_infeasible = sw.status == Status::PrimalInfeasible;
  // The redesign: N = 10 and X_f(r2) steer x0 to r2.
  RedesignedTrackingMpc redesign(mdl, Z, {vec1(r2)}, {10});
  sim::Trace red = nominal_closed_loop(redesign, mdl, x0, Reference::constant(vec1(r2)), 60);
  const Index red_failures = red.failed_steps();
  const Vector red_final = red.x_end;
  return Fig1Loops{std::move(loop),   loop_failures,  loop_final,   sw.status, sw.fallback,
                   switch_infeasible, std::move(red), red_failures, red_final};
}

std::string closed_loop_csv(const sim::Trace& loop) {
  std::ostringstream csv;  // written atomically with the summary
  csv << std::setprecision(12) << "k,x1,x2,u1,u2,status\n";
  for (Index k = 0; k < kSteps; ++k) {
    csv << k << "," << loop.x(k, 0) << "," << loop.x(k, 1) << "," << loop.u(k, 0) << ","
        << loop.u(k, 1) << "," << trackmpc::to_string(loop.status[static_cast<std::size_t>(k)])
        << "\n";
  }
  return csv.str();
}

nlohmann::json fig1_summary(TrackingMpc& mpc3, const Vector& x0, const Fig1Sets& st,
                            const Fig1Loops& lp) {
  const double r1 = kR1, r2 = kR2;
  const Index k1 = kSwitchStep;
  return {{"kind", "fig1"},
          {"title", "Tracking MPC (6) of the double integrator: feasible sets (seed Fig. 1)"},
          {"x0", vector_json(x0)},
          {"r1", r1},
          {"r2", r2},
          {"x_r1", vector_json(mpc3.target().solve(vec1(r1)).x_s)},
          {"x_r2", vector_json(mpc3.target().solve(vec1(r2)).x_s)},
          {"sets",
           {{"X_f(r1)", polygon_json(st.Xf1)},
            {"X_f(r2)", polygon_json(st.Xf2)},
            {"X_3(r1)", polygon_json(st.X3r1)},
            {"X_3(r2)", polygon_json(st.X3r2)},
            {"X_10(r2)", polygon_json(st.X10r2)}}},
          {"terminal_facets",
           {{"X_f(r1)", mpc3.terminal_set(vec1(r1)).num_constraints()},
            {"X_f(r2)", mpc3.terminal_set(vec1(r2)).num_constraints()}}},
          {"trajectory_r1", trajectory_json(lp.loop)},
          {"trajectory_redesign_r2", trajectory_json(lp.red)},
          {"facts",
           {{"x0_in_X3_r1", st.in31},
            {"x0_in_X3_r2", st.in32},
            {"X3_r1_X3_r2_disjoint", st.disjoint},
            {"smallest_N_with_x0_in_XN_r2", st.smallest},
            {"switch_step", k1},
            {"switch_to_r2_infeasible", lp.switch_infeasible},
            {"switch_fallback", to_string(lp.switch_fallback)},
            {"closed_loop_r1_failures", lp.loop_failures},
            {"redesign_failures", lp.red_failures},
            {"final_state_r1", vector_json(lp.loop_final)},
            {"final_state_redesign", vector_json(lp.red_final)}}},
          {"weights", "Q = R = I, LQR K and P, lambda = 0.99 (theory.md B.2)"},
          {"files", {"closed_loop_r1.csv"}}};
}

void print_fig1(std::ostream& out, const model::LinearModel& mdl, const nlohmann::json& summary,
                const Fig1Sets& st, const Fig1Loops& lp) {
  // The terminal ingredients of theory.md B.2: LQR with Q = R = I (u = K x).
  const model::LqrResult lq =
      model::lqr(mdl.A(), mdl.B(), Matrix::Identity(2, 2), Matrix::Identity(2, 2));
  const Eigen::IOFormat row_format(6, Eigen::DontAlignCols, ", ", "; ", "", "", "[", "]");
  out << "  LQR (Q = R = I): K = " << lq.K.format(row_format) << ", P = " << lq.P.format(row_format)
      << "\n";
  out << "  X_f(r1) has " << summary["terminal_facets"]["X_f(r1)"] << " facets, X_f(r2) "
      << summary["terminal_facets"]["X_f(r2)"] << "\n"
      << "  x0 = (2.91, -1.83): in X_3(r1) " << (st.in31 ? "yes" : "no") << ", in X_3(r2) "
      << (st.in32 ? "yes" : "no")
      << "; X_3(r1) and X_3(r2) disjoint: " << (st.disjoint ? "yes" : "no") << "\n"
      << "  smallest N with x0 in X_N(r2): " << st.smallest << "\n"
      << "  closed loop to r1: " << lp.loop_failures << " infeasible steps, final state ("
      << lp.loop_final(0) << ", " << lp.loop_final(1) << ")\n"
      << "  switching to r2 at k = " << kSwitchStep << ": " << trackmpc::to_string(lp.switch_status)
      << " (fallback: " << to_string(lp.switch_fallback) << "); redesign N = 10 reaches ("
      << lp.red_final(0) << ", " << lp.red_final(1) << ")\n";
}

int run_fig1(const std::filesystem::path& dir, std::ostream& out) {
  const model::LinearModel mdl = double_integrator();
  const Constraints Z = seed_constraints();
  const Vector x0 = vec2(2.91, -1.83);
  TrackingMpcSettings s3;
  s3.horizon = 3;
  TrackingMpc mpc3(mdl, Z, s3);
  TrackingMpcSettings s10;
  s10.horizon = 10;
  TrackingMpc mpc10(mdl, Z, s10);

  const Fig1Sets st = compute_sets(mdl, Z, mpc3, mpc10, x0);
  const Fig1Loops lp = run_loops(mdl, Z, s3, mpc3, x0);
  const std::string csv = closed_loop_csv(lp.loop);
  const nlohmann::json summary = fig1_summary(mpc3, x0, st, lp);
  io::write_text_atomic(dir / "closed_loop_r1.csv", csv);
  io::write_text_atomic(dir / "summary.json", summary.dump(2) + "\n");
  print_fig1(out, mdl, summary, st, lp);
  const bool ok = st.in31 && !st.in32 && st.disjoint && st.smallest == 10 && lp.switch_infeasible &&
                  lp.loop_failures == 0 && lp.red_failures == 0;
  return ok ? 0 : 1;
}

}  // namespace

TRACKMPC_REGISTER_DEMO("fig1",
                       "seed Fig. 1: feasible sets of the tracking MPC (6), N = 3 and 10, and "
                       "the loss of feasibility when the setpoint changes",
                       10, run_fig1);
