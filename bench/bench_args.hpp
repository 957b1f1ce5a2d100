#pragma once
// Command-line arguments of the benchmark programs (internal to bench/). Counts are parsed
// strictly: a typo ("2o", "-5", "--reps") is an error that names the argument, not 0 repetitions
// and a table of zeros; -h / --help prints the usage.
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>

namespace trackmpc::bench {

/// Prints `usage` to stdout and exits with status 0 if any argument is -h or --help.
inline void exit_on_help(int argc, char** argv, const char* usage) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "-h") == 0 || std::strcmp(argv[i], "--help") == 0) {
      std::printf("usage: %s\n", usage);
      std::exit(0);
    }
  }
}

/// True if `text` is a whole decimal integer that fits a long (no sign, spaces or suffix).
inline bool is_count(const char* text) {
  if (text == nullptr || *text < '0' || *text > '9') return false;
  errno = 0;
  char* end = nullptr;
  std::strtol(text, &end, 10);
  return errno == 0 && *end == '\0';
}

/// argv[i] as an integer from `min_value` to INT_MAX, or `fallback` if there is no argv[i].
/// Anything else prints "<name> (argument i): expected an integer from min_value to INT_MAX,
/// got '…'" and the usage to stderr, and exits with status 2.
inline long count_argument(int argc, char** argv, int i, const char* name, long fallback,
                           long min_value, const char* usage) {
  if (i >= argc) return fallback;
  const long value = is_count(argv[i]) ? std::strtol(argv[i], nullptr, 10) : min_value - 1;
  if (!is_count(argv[i]) || value < min_value || value > INT_MAX) {
    std::fprintf(stderr,
                 "%s (argument %d): expected an integer from %ld to %d, got '%s'\nusage: %s\n",
                 name, i, min_value, INT_MAX, argv[i], usage);
    std::exit(2);
  }
  return value;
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
