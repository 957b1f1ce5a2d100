#pragma once
// Private helpers for reading YAML with located errors (used by scenario*.cpp and plan.cpp).
// Every read names the key path and, on failure, throws ParseError at the node's line/column.
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <initializer_list>
#include <map>
#include <string>
#include <vector>

#include "trackmpc/core/error.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/io/scenario.hpp"

namespace trackmpc::io::detail {

/// The whole text of an input file; ParseError(path, 0, 0) when it cannot be read, saying why
/// (a folder given as the file, a missing file, no permission).
std::string read_input_file(const std::filesystem::path& path);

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

/// One `expect:` entry, {min: a, max: b} with either end optional and a <= b.
ExpectedRange parse_range(const YamlReader& in, const YAML::Node& node, const std::string& path);

/// One item of a `variants:` list: its name, description and the root map of its run (its own
/// sections, completed with the file's; see variant_roots).
struct VariantRoot {
  std::string name, description;
  YAML::Node root;
  SourceLocation location;  ///< of the item
};

/// The `variants:` list of `root` (empty when there is none). Each item is a map with a `name`
/// (one folder name, unique), an optional `description` and any of `allowed` (which should list
/// name and description). Its root map holds its own sections, then the file's (all but
/// `variants`): a map without its own `kind` is completed key by key, recursively (`expect` one
/// level deep: one range per statistic), a map with a `kind`, a list or a value replaces the
/// file's. The file's nodes are shared, not copied, so every key keeps its line and column.
std::vector<VariantRoot> variant_roots(const YamlReader& in, const YAML::Node& root,
                                       std::initializer_list<const char*> allowed);

/// Runs `f` (parsing or setting up a variant) and adds "(in variant 'name')" to the message of
/// the ParseError it throws, at the same place.
template <typename F>
auto in_variant(const std::string& name, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const ParseError& e) {
    const std::string prefix =
        e.file() + ":" + std::to_string(e.line()) + ":" + std::to_string(e.column()) + ": ";
    const std::string what = std::string(e.what()).substr(prefix.size());
    throw ParseError(e.file(), e.line(), e.column(), what + " (in variant '" + name + "')");
  }
}

}  // namespace trackmpc::io::detail
