#pragma once
// The demos behind `trackmpc demo` (and `./run demo`). A demo is a list of files in examples/,
// each run by exactly what `trackmpc run FILE` does (run_file in cmd_common.hpp) into
// OUT/<name>/ (one file) or OUT/<name>/<file stem>/ (several). `trackmpc demo` runs them in
// `order` and prints their summary lines.
//
// Every output folder holds a summary.json whose "kind" names its figure maker (plot.py's
// generic kinds or a key of KINDS in python/trackmpc/figures/*.py).
#include <filesystem>
#include <string>
#include <vector>

namespace trackmpc::apps {

struct Demo {
  std::string name;                ///< folder name under OUT and the name on the command line
  std::string description;         ///< one line for `trackmpc demo --list`
  int order = 0;                   ///< demos run in increasing order
  std::vector<std::string> files;  ///< the example files it runs (names in examples/)
};

/// Every demo, sorted by order then name.
std::vector<Demo> registered_demos();

/// `trackmpc demo`: lists the demos, or runs those named in `only` (all when empty) into
/// out_dir, reading their files from examples_dir. Returns the exit code.
int run_demos(const std::string& out_dir, const std::vector<std::string>& only, bool list,
              const std::filesystem::path& examples_dir);

/// The examples folder of the source tree this binary was built from.
std::filesystem::path default_examples_dir();

}  // namespace trackmpc::apps
