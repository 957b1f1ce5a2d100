#include "io/csv_reader.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "trackmpc/core/error.hpp"

namespace trackmpc::io::detail {

void read_reference_csv(const std::string& path, Index ny, std::vector<double>& times,
                        std::vector<Vector>& values) {
  std::ifstream f(path);
  if (!f) throw ParseError(path, 0, 0, "cannot open the file for reading");
  times.clear();
  values.clear();
  std::string line;
  int line_no = 0;
  while (std::getline(f, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    // A first line that does not start like a number is a header.
    const char c0 = line[first];
    if (times.empty() && line_no == 1 &&
        !(std::isdigit(static_cast<unsigned char>(c0)) || c0 == '-' || c0 == '+' || c0 == '.')) {
      continue;
    }
    std::vector<double> fields;
    std::size_t pos = 0;
    while (true) {
      const std::size_t comma = line.find(',', pos);
      const std::string field =
          line.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
      const char* begin = field.c_str();
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(begin, &end);
      while (end != nullptr && (*end == ' ' || *end == '\t')) ++end;
      if (end == begin || *end != '\0' || !std::isfinite(v)) {
        throw ParseError(path, line_no, static_cast<int>(pos) + 1,
                         "expected a finite number, got '" + field + "'");
      }
      fields.push_back(v);
      if (comma == std::string::npos) break;
      pos = comma + 1;
    }
    if (static_cast<Index>(fields.size()) != ny + 1) {
      throw ParseError(path, line_no, 1,
                       "expected " + std::to_string(ny + 1) + " columns (time and " +
                           std::to_string(ny) + " reference values), got " +
                           std::to_string(fields.size()));
    }
    if (!times.empty() && !(fields[0] > times.back())) {
      throw ParseError(path, line_no, 1, "expected times in increasing order");
    }
    times.push_back(fields[0]);
    Vector r(ny);
    for (Index i = 0; i < ny; ++i) r(i) = fields[static_cast<std::size_t>(i) + 1];
    values.push_back(r);
  }
  if (times.empty()) throw ParseError(path, line_no, 1, "expected at least one data row");
}

}  // namespace trackmpc::io::detail
