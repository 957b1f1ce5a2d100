#pragma once
// Command-line arguments of the benchmark programs (internal to bench/), parsed with CLI11 as the
// trackmpc CLI's are: positional and optional, counts from 1 to INT_MAX (a typo such as "2o" or
// "0" is an error naming the argument, not 0 repetitions and a table of zeros), --help.
#include <CLI/CLI.hpp>
#include <climits>
#include <cstdio>
#include <exception>

namespace trackmpc::bench {

/// A positional count of `app`: an integer from 1 to INT_MAX, `value`'s value if absent.
template <class T>
CLI::Option* add_count(CLI::App& app, const char* name, T& value, const char* what) {
  return app.add_option(name, value, what)
      ->check(CLI::Range(static_cast<T>(1), static_cast<T>(INT_MAX)))
      ->capture_default_str();
}

/// main() of a benchmark: runs `body`, and turns an exception (a missing or malformed problem
/// file, an unknown problem name) into "<program>: <what>" on stderr and exit status 1.
template <class Body>
int run_reporting_errors(const char* program, Body body, int argc, char** argv) {
  try {
    return body(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return 1;
  }
}

}  // namespace trackmpc::bench
