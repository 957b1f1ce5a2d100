#pragma once
// Private helpers for reading YAML with located errors (used by scenario.cpp and plan.cpp).
// Every read names the key path and, on failure, throws ParseError at the node's line/column.
#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <map>
#include <string>

#include "trackmpc/core/error.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/io/scenario.hpp"

namespace trackmpc::io::detail {

class YamlReader {
 public:
  YamlReader(std::string file, std::map<std::string, SourceLocation>* locations)
      : file_(std::move(file)), locations_(locations) {}

  const std::string& file() const { return file_; }

  /// Parses a whole document; YAML syntax errors become ParseErrors.
  YAML::Node parse(const std::string& text) const;

  [[noreturn]] void fail(const YAML::Node& node, const std::string& path,
                         const std::string& what) const;
  [[noreturn]] void fail(const YAML::Mark& mark, const std::string& path,
                         const std::string& what) const;

  /// Requires a map whose keys are all in `allowed` (no duplicates) and records the location of
  /// every value under path.key.
  void expect_map(const YAML::Node& node, const std::string& path,
                  std::initializer_list<const char*> allowed) const;
  /// The value of a required key (fails at the map when missing).
  YAML::Node required(const YAML::Node& map, const std::string& path, const char* key) const;

  double number(const YAML::Node& node, const std::string& path, bool allow_inf = false) const;
  int integer(const YAML::Node& node, const std::string& path) const;
  bool boolean(const YAML::Node& node, const std::string& path) const;
  std::string text(const YAML::Node& node, const std::string& path) const;
  /// A string that names an output folder (out/<name>): one path component, not empty, not
  /// "." or "..", no control characters.
  std::string output_name(const YAML::Node& node, const std::string& path) const;
  /// One of `choices` (error lists them).
  std::string choice(const YAML::Node& node, const std::string& path,
                     std::initializer_list<const char*> choices) const;

  /// A matrix as a list of rows, a scalar for 1x1, or a flat list of k numbers where the
  /// expected shape is 1xk or kx1. rows/cols < 0 mean "any".
  Matrix matrix(const YAML::Node& node, const std::string& path, Index rows, Index cols) const;
  /// A square n x n weight: a matrix, a flat list of n numbers (the diagonal) or a scalar q
  /// (q·I). n < 0: n taken from the matrix.
  Matrix weight(const YAML::Node& node, const std::string& path, Index n) const;
  /// A vector: a flat list (size < 0: any size), or a scalar: size 1, or broadcast to `size`
  /// entries when `broadcast`.
  Vector vector(const YAML::Node& node, const std::string& path, Index size, bool broadcast = false,
                bool allow_inf = false) const;

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string file_;
  std::map<std::string, SourceLocation>* locations_;
};

}  // namespace trackmpc::io::detail
