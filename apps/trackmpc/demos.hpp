#pragma once
// The demo registry behind `trackmpc demo` (and `./run demo`). Each demo lives in its own
// apps/trackmpc/demo_<name>.cpp and registers itself with TRACKMPC_REGISTER_DEMO; `trackmpc demo`
// runs them in `order`, each writing into OUT/<name>/ and printing a few summary lines.
//
// A demo writes OUT/<name>/summary.json with a "kind" field naming the figure maker (a key of
// KINDS in one of python/trackmpc/figures/*.py), plus any CSV/JSON data the figures need.
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace trackmpc::apps {

struct Demo {
  std::string name;         ///< folder name under OUT and the name on the command line
  std::string description;  ///< one line for `trackmpc demo --list`
  int order = 0;            ///< demos run in increasing order
  /// Runs the demo, writes into `dir` (already created), prints summary lines to `summary`.
  /// Returns 0 on success; a non-zero value makes `trackmpc demo` fail.
  std::function<int(const std::filesystem::path& dir, std::ostream& summary)> run;
};

/// Every registered demo, sorted by order then name.
std::vector<Demo> registered_demos();

/// Used by TRACKMPC_REGISTER_DEMO at static-initialisation time.
bool register_demo(Demo demo);

}  // namespace trackmpc::apps

#define TRACKMPC_DEMO_CONCAT2(a, b) a##b
#define TRACKMPC_DEMO_CONCAT(a, b) TRACKMPC_DEMO_CONCAT2(a, b)
/// TRACKMPC_REGISTER_DEMO("fig1", "the seed's Fig. 1 ...", 10, run_fig1);
#define TRACKMPC_REGISTER_DEMO(name, description, order, fn)                    \
  static const bool TRACKMPC_DEMO_CONCAT(trackmpc_demo_registered_, __LINE__) = \
      ::trackmpc::apps::register_demo({name, description, order, fn})
