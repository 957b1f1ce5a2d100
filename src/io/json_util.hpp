#pragma once
// Private: Eigen <-> nlohmann::json (nlohmann is a private dependency of the library).
#include <nlohmann/json.hpp>
#include <string>

#include "trackmpc/core/types.hpp"

namespace trackmpc::io {
struct PeriodicStatistics;
struct TraceStatistics;
}  // namespace trackmpc::io

namespace trackmpc::io::detail {

/// The limit cycle of a periodic or harmonic run as JSON (summary.json's "periodic"; run.cpp).
nlohmann::json periodic_json(const PeriodicStatistics& p);
/// One line about it for `trackmpc run` ("  limit cycle V_p = ..."; run.cpp).
std::string periodic_line(const PeriodicStatistics& p, bool harmonic);

/// A run's statistics as summary.json's "statistics" (write.cpp; the same for every result kind).
nlohmann::json statistics_json(const TraceStatistics& st);

/// A vector as a JSON list (non-finite entries become null).
inline nlohmann::json vec_json(const Vector& v) {
  nlohmann::json j = nlohmann::json::array();
  for (Index i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}

/// A matrix as a list of rows.
inline nlohmann::json mat_json(const Matrix& M) {
  nlohmann::json j = nlohmann::json::array();
  for (Index i = 0; i < M.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Index k = 0; k < M.cols(); ++k) row.push_back(M(i, k));
    j.push_back(row);
  }
  return j;
}

}  // namespace trackmpc::io::detail
