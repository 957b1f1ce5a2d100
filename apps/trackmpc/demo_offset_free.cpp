// Demo "offset_free": offset-free control with a disturbance model (seed eqs. (10)–(11),
// theory.md D) on the nonlinear CSTR of Pannocchia & Rawlings (AIChE J. 2003). The plant is the
// nonlinear reactor (RK4), the controller is linear (exact target for the controlled outputs c
// and h, LQR regulator) around the steady state, the unmeasured inlet flow F0 steps up by 10 %
// at t = 10 min. Two loops on identical plants:
//   * the paper's disturbance model, n_d = p = 3 (output disturbances on c and h and an input
//     disturbance entering like the outlet flow F): offset-free;
//   * output disturbances on c and h only (n_d = 2 < p): the level (and c) keep an offset.
// Writes cstr.csv and summary.json, prints the final offsets.
#include <iomanip>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "demos.hpp"
#include "trackmpc/io/write.hpp"
#include "trackmpc/sim/cstr_offset_free.hpp"

namespace {

using namespace trackmpc;

int run_offset_free(const std::filesystem::path& dir, std::ostream& out) {
  const sim::CstrParameters p;
  const sim::CstrSteadyState ss = sim::cstr_steady_state(p);
  const sim::CstrLinearisation lin = sim::cstr_linearise(p, ss, 1.0);
  const sim::CstrDisturbanceModels dms = sim::cstr_disturbance_models(lin);
  const Index steps = 60, at = 10;
  const sim::CstrOffsetFreeRun a = sim::run_cstr_offset_free(dms.paper, steps, at, p);
  const sim::CstrOffsetFreeRun b = sim::run_cstr_offset_free(dms.outputs_only, steps, at, p);

  std::ostringstream csv;  // written atomically with the summary
  csv << std::setprecision(12);
  csv << "t,F0,c_with,T_with,h_with,c_without,T_without,h_without,Tc_with,F_with,Tc_without,"
         "F_without,d1_with,d2_with,d3_with,d1_without,d2_without\n";
  for (Index k = 0; k < steps; ++k) {
    const std::size_t i = std::size_t(k);
    csv << double(k) << "," << (k >= at ? 1.1 : 1.0) * p.F0;
    for (Index j = 0; j < 3; ++j) csv << "," << a.y[i][j] + ss.x[j];
    for (Index j = 0; j < 3; ++j) csv << "," << b.y[i][j] + ss.x[j];
    for (Index j = 0; j < 2; ++j) csv << "," << a.u[i][j] + ss.u[j];
    for (Index j = 0; j < 2; ++j) csv << "," << b.u[i][j] + ss.u[j];
    for (Index j = 0; j < 3; ++j) csv << "," << a.d_hat[i][j];
    for (Index j = 0; j < 2; ++j) csv << "," << b.d_hat[i][j];
    csv << "\n";
  }
  nlohmann::json summary = {
      {"kind", "offset_free"},
      {"description",
       "nonlinear CSTR (Pannocchia & Rawlings 2003), inlet flow +10% at t=10 min; linear "
       "target + LQR with the offset-free Kalman estimator; disturbance model n_d=3 (paper) vs "
       "n_d=2 (output disturbances on c and h only)"},
      {"steady_state",
       {{"c", ss.x[0]}, {"T", ss.x[1]}, {"h", ss.x[2]}, {"Tc", ss.u[0]}, {"F", ss.u[1]}}},
      {"cstr",
       {{"offset_c_with", a.offset_c},
        {"offset_h_with", a.offset_h},
        {"offset_c_without", b.offset_c},
        {"offset_h_without", b.offset_h}}},
      {"files", {"cstr.csv"}}};
  io::write_text_atomic(dir / "cstr.csv", csv.str());
  io::write_text_atomic(dir / "summary.json", summary.dump(2) + "\n");
  out << std::scientific << std::setprecision(2);
  out << "offset_free (CSTR): final |c - c_s|, |h - h_s| with n_d = 3: " << a.offset_c << ", "
      << a.offset_h << "; with n_d = 2: " << b.offset_c << ", " << b.offset_h << "\n";
  return a.offset_c < 1e-6 && a.offset_h < 1e-6 && b.offset_h > 1e-3 ? 0 : 1;
}

}  // namespace

TRACKMPC_REGISTER_DEMO("offset_free",
                       "offset-free control of the nonlinear CSTR of Pannocchia & Rawlings "
                       "(2003) with and without an adequate disturbance model",
                       40, run_offset_free);
