#pragma once
// Text shared by the io tests: the smallest valid scenario (the seed's double integrator under
// the MPC for tracking, N = 3, r = 4.5) and a replace-once helper.
#include <gtest/gtest.h>

#include <string>

namespace trackmpc::test {

inline const char* const kBaseScenario = R"(model:
  A: [[1, 1], [0, 1]]
  B: [[0, 0.5], [1, 0.5]]
  C: [[1, 0]]
constraints:
  x: {min: -5, max: 5}
  u: {min: -0.3, max: 0.3}
controller:
  kind: mpc_for_tracking
  N: 3
reference:
  kind: piecewise_constant
  steps:
    - {time: 0, value: 4.5}
duration: 10
)";

/// `s` with the first `from` replaced by `to` (a test failure if `from` is absent).
inline std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

}  // namespace trackmpc::test
