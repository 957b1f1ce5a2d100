#pragma once
// Private: the reference CSV of a scenario (columns: time, r_1..r_ny; one optional header line).
#include <string>
#include <vector>

#include "trackmpc/core/types.hpp"

namespace trackmpc::io::detail {

/// Reads rows "t, r_1, ..., r_ny" with strictly increasing t. Throws ParseError naming the CSV
/// file, its line and column (1-based, the column of the offending field).
void read_reference_csv(const std::string& path, Index ny, std::vector<double>& times,
                        std::vector<Vector>& values);

}  // namespace trackmpc::io::detail
