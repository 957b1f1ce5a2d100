#include "io/yaml_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "trackmpc/core/check.hpp"

namespace trackmpc::io::detail {
namespace {

const char* type_name(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null: return "nothing (null)";
    case YAML::NodeType::Scalar: return "a scalar";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a map";
    default: return "an undefined value";
  }
}

std::string quoted(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  return type_name(node);
}

}  // namespace

std::string read_input_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ParseError(path.string(), 0, 0, "is a directory, expected a YAML file");
  }
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    throw ParseError(
        path.string(), 0, 0,
        std::string("cannot open the file for reading (") + std::strerror(errno) + ")");
  }
  std::ostringstream os;
  os << f.rdbuf();
  return os.str();
}

YAML::Node YamlReader::parse(const std::string& text) const {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ParseError(file_, e.mark.line + 1, e.mark.column + 1, "YAML syntax error: " + e.msg);
  }
}

void YamlReader::fail(const YAML::Mark& mark, const std::string& path,
                      const std::string& what) const {
  const int line = mark.is_null() ? 0 : mark.line + 1;
  const int column = mark.is_null() ? 0 : mark.column + 1;
  throw ParseError(file_, line, column, (path.empty() ? std::string() : path + ": ") + what);
}

void YamlReader::fail(const YAML::Node& node, const std::string& path,
                      const std::string& what) const {
  fail(node.IsDefined() ? node.Mark() : YAML::Mark::null_mark(), path, what);
}

void YamlReader::expect_map(const YAML::Node& node, const std::string& path,
                            std::initializer_list<const char*> allowed) const {
  if (!node.IsMap()) {
    fail(node, path, std::string("expected a map (key: value lines), got ") + type_name(node));
  }
  std::set<std::string> seen;
  for (auto it = node.begin(); it != node.end(); ++it) {
    // A copy, not a reference: it-> returns a temporary proxy, a reference into it would dangle
    // (found by ASan: stack-use-after-scope).
    const YAML::Node key = it->first;
    if (!key.IsScalar())
      fail(key, path, "expected a plain key, got " + std::string(type_name(key)));
    const std::string name = key.Scalar();
    bool known = false;
    for (const char* a : allowed) known = known || name == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(key, join(path, name), "unknown key (expected one of: " + list + ")");
    }
    if (!seen.insert(name).second) fail(key, join(path, name), "duplicate key");
    if (locations_ != nullptr) {
      const YAML::Mark m = it->second.IsNull() ? key.Mark() : it->second.Mark();
      (*locations_)[join(path, name)] = SourceLocation{m.line + 1, m.column + 1};
    }
  }
}

YAML::Node YamlReader::required(const YAML::Node& map, const std::string& path,
                                const char* key) const {
  const YAML::Node value = map[key];
  if (!value.IsDefined()) {
    fail(map, path, std::string("missing key '") + key + "'");
  }
  return value;
}

double YamlReader::number(const YAML::Node& node, const std::string& path, bool allow_inf) const {
  if (!node.IsScalar()) fail(node, path, std::string("expected a number, got ") + type_name(node));
  double value = 0.0;
  if (!YAML::convert<double>::decode(node, value)) {
    fail(node, path, "expected a number, got " + quoted(node));
  }
  if (std::isnan(value)) fail(node, path, "expected a number, got NaN");
  if (std::isinf(value) && !allow_inf) {
    fail(node, path, "expected a finite number, got " + quoted(node));
  }
  return value;
}

int YamlReader::integer(const YAML::Node& node, const std::string& path) const {
  const double value = number(node, path);
  if (value != std::floor(value) || std::abs(value) > 1e9) {
    fail(node, path, "expected an integer, got " + quoted(node));
  }
  return static_cast<int>(value);
}

bool YamlReader::boolean(const YAML::Node& node, const std::string& path) const {
  bool value = false;
  if (!node.IsScalar() || !YAML::convert<bool>::decode(node, value)) {
    fail(node, path, "expected true or false, got " + quoted(node));
  }
  return value;
}

std::string YamlReader::text(const YAML::Node& node, const std::string& path) const {
  if (!node.IsScalar()) fail(node, path, std::string("expected a string, got ") + type_name(node));
  return node.Scalar();
}

std::string YamlReader::output_name(const YAML::Node& node, const std::string& path) const {
  const std::string value = text(node, path);
  bool bad = value.empty() || value == "." || value == "..";
  for (const char c : value) {
    bad = bad || c == '/' || c == '\\' || static_cast<unsigned char>(c) < 0x20;
  }
  if (bad) {
    fail(node, path,
         "expected a non-empty name without '/', '\\' or control characters, not '.' or '..' "
         "(it names the output folder out/<name>), got '" +
             value + "'");
  }
  return value;
}

std::string YamlReader::choice(const YAML::Node& node, const std::string& path,
                               std::initializer_list<const char*> choices) const {
  const std::string value = text(node, path);
  std::string list;
  for (const char* c : choices) {
    if (value == c) return value;
    list += (list.empty() ? "" : ", ") + std::string(c);
  }
  fail(node, path, "expected one of " + list + ", got '" + value + "'");
}

Matrix YamlReader::matrix(const YAML::Node& node, const std::string& path, Index rows,
                          Index cols) const {
  auto expected = [&] {
    if (rows >= 0 && cols >= 0) return "expected a " + shape_string(rows, cols) + " matrix";
    if (rows >= 0) return "expected a matrix with " + std::to_string(rows) + " rows";
    if (cols >= 0) return "expected a matrix with " + std::to_string(cols) + " columns";
    return std::string("expected a matrix (a list of rows)");
  };
  Matrix M;
  if (node.IsScalar()) {
    M.resize(1, 1);
    M(0, 0) = number(node, path);
  } else if (node.IsSequence() && node.size() > 0 && node[0].IsScalar()) {
    // A flat list: a single row or column, whichever the expected shape allows.
    const Index k = static_cast<Index>(node.size());
    Vector v(k);
    for (Index i = 0; i < k; ++i) {
      const YAML::Node e = node[static_cast<std::size_t>(i)];
      if (!e.IsScalar()) fail(e, path, expected() + ", got a list mixing numbers and lists");
      v(i) = number(e, path);
    }
    const bool as_row =
        (rows == 1 && (cols < 0 || cols == k)) || (rows < 0 && cols == k) || (rows < 0 && cols < 0);
    const bool as_column = (cols == 1 && (rows < 0 || rows == k)) || (cols < 0 && rows == k);
    if (as_row) {
      M = v.transpose();
    } else if (as_column) {
      M = v;
    } else {
      fail(node, path, expected() + ", got a flat list of " + std::to_string(k) + " numbers");
    }
  } else if (node.IsSequence() && node.size() > 0) {
    const Index r = static_cast<Index>(node.size());
    Index c = -1;
    for (Index i = 0; i < r; ++i) {
      const YAML::Node row = node[static_cast<std::size_t>(i)];
      if (!row.IsSequence()) {
        fail(row, path,
             expected() + ": row " + std::to_string(i + 1) + " is " + type_name(row) +
                 ", not a list of numbers");
      }
      const Index ci = static_cast<Index>(row.size());
      if (c < 0) {
        c = ci;
        M.resize(r, c);
      } else if (ci != c) {
        fail(row, path,
             expected() + ": row " + std::to_string(i + 1) + " has " + std::to_string(ci) +
                 " entries, row 1 has " + std::to_string(c));
      }
      for (Index j = 0; j < c; ++j) M(i, j) = number(row[static_cast<std::size_t>(j)], path);
    }
  } else {
    fail(node, path,
         expected() + ", got " + (node.IsSequence() ? "an empty list" : type_name(node)));
  }
  if ((rows >= 0 && M.rows() != rows) || (cols >= 0 && M.cols() != cols)) {
    fail(node, path, expected() + ", got " + shape_string(M.rows(), M.cols()));
  }
  if (M.cols() == 0) fail(node, path, expected() + ", got empty rows");
  return M;
}

Matrix YamlReader::weight(const YAML::Node& node, const std::string& path, Index n) const {
  if (node.IsScalar()) {
    const double q = number(node, path);
    return Matrix::Identity(n < 0 ? 1 : n, n < 0 ? 1 : n) * q;
  }
  if (node.IsSequence() && node.size() > 0 && node[0].IsScalar() && n != 1) {
    const Vector d = vector(node, path, n);
    return d.asDiagonal();
  }
  return matrix(node, path, n, n);
}

Vector YamlReader::vector(const YAML::Node& node, const std::string& path, Index size,
                          bool broadcast, bool allow_inf) const {
  const std::string expected = size >= 0
                                   ? "expected a list of " + std::to_string(size) + " numbers" +
                                         (broadcast ? " (or one number for all)" : "")
                                   : std::string("expected a list of numbers");
  if (node.IsScalar()) {
    const double v = number(node, path, allow_inf);
    if (size == 1 || size < 0) return Vector::Constant(1, v);
    if (broadcast) return Vector::Constant(size, v);
    fail(node, path, expected + ", got one number");
  }
  if (!node.IsSequence()) fail(node, path, expected + ", got " + type_name(node));
  const Index k = static_cast<Index>(node.size());
  if (size >= 0 && k != size) fail(node, path, expected + ", got " + std::to_string(k));
  if (k == 0) fail(node, path, expected + ", got an empty list");
  Vector v(k);
  for (Index i = 0; i < k; ++i) {
    const YAML::Node e = node[static_cast<std::size_t>(i)];
    if (!e.IsScalar())
      fail(e, path, expected + ", got " + type_name(e) + " as entry " + std::to_string(i + 1));
    v(i) = number(e, path, allow_inf);
  }
  return v;
}

namespace {

// A variant's section `over` completed with what the file's section `base` has and `over` has
// not, key by key and recursively (`deep`); a map that names its own `kind` replaces the file's
// whole map (another kind of reference, estimator, ...), a list or a value replaces it too.
// Only `over` (the variant's own nodes) is modified; the file's nodes are shared, not copied,
// so that every key keeps its line and column.
void complete_with(YAML::Node over, const YAML::Node& base, bool deep) {
  const YAML::Node& own = over;
  if (!over.IsMap() || !base.IsMap() || own["kind"].IsDefined()) return;
  for (auto it = base.begin(); it != base.end(); ++it) {
    const YAML::Node key = it->first;
    const std::string name = key.Scalar();
    if (!own[name].IsDefined()) {
      over[name] = it->second;
    } else if (deep) {
      complete_with(over[name], it->second, true);
    }
  }
}

}  // namespace

std::vector<VariantRoot> variant_roots(const YamlReader& in, const YAML::Node& root,
                                       std::initializer_list<const char*> allowed) {
  std::vector<VariantRoot> out;
  const YAML::Node list = root["variants"];
  if (!list.IsDefined()) return out;
  if (!list.IsSequence() || list.size() == 0) {
    in.fail(list, "variants", "expected a non-empty list of variants ({name: ..., ...})");
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "variants[" + std::to_string(i) + "]";
    const YAML::Node item = list[i];
    in.expect_map(item, path, allowed);
    VariantRoot v;
    v.name = in.output_name(in.required(item, path, "name"), path + ".name");
    for (const VariantRoot& w : out) {
      if (w.name == v.name)
        in.fail(item["name"], path + ".name", "duplicate variant name '" + v.name + "'");
    }
    if (item["description"].IsDefined()) {
      v.description = in.text(item["description"], YamlReader::join(path, "description"));
    }
    v.location = {item.Mark().line + 1, item.Mark().column + 1};
    v.root = YAML::Node(YAML::NodeType::Map);  // the variant's sections, then the file's
    for (auto it = item.begin(); it != item.end(); ++it) {
      const YAML::Node key = it->first;
      if (key.Scalar() != "name" && key.Scalar() != "description")
        v.root[key.Scalar()] = it->second;
    }
    for (auto it = root.begin(); it != root.end(); ++it) {
      const YAML::Node key = it->first;
      const std::string k = key.Scalar();
      if (k == "variants") continue;
      const YAML::Node& own = v.root;
      if (!own[k].IsDefined()) {
        v.root[k] = it->second;
      } else {
        complete_with(v.root[k], it->second, k != "expect");
      }
    }
    out.push_back(std::move(v));
  }
  return out;
}

// One `expect:` entry: {min: a, max: b}, either end optional, a <= b.
ExpectedRange parse_range(const YamlReader& in, const YAML::Node& node, const std::string& path) {
  in.expect_map(node, path, {"min", "max"});
  if (!node["min"].IsDefined() && !node["max"].IsDefined()) {
    in.fail(node, path, "expected min and/or max");
  }
  ExpectedRange r;
  if (node["min"].IsDefined()) r.min = in.number(node["min"], YamlReader::join(path, "min"));
  if (node["max"].IsDefined()) r.max = in.number(node["max"], YamlReader::join(path, "max"));
  if (r.min > r.max) in.fail(node, path, "expected min <= max");
  return r;
}

}  // namespace trackmpc::io::detail
