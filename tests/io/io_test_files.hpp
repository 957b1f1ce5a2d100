#pragma once
// Text shared by the io tests: the smallest valid scenario (the seed's double integrator under
// the MPC for tracking, N = 3, r = 4.5), a replace-once helper and the checks of a located error.
#include <gtest/gtest.h>

#include <string>

#include "trackmpc/core/error.hpp"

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

/// The checks of a located file error: on `line`, naming `key`, saying `words` ("" for any).
inline void expect_located(const ParseError& e, int line, const std::string& key,
                           const std::string& words) {
  EXPECT_EQ(e.line(), line) << e.what();
  EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
}

}  // namespace trackmpc::test
