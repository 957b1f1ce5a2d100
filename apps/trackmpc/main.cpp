// The trackmpc command-line tool: a thin client of the public API.
#include <CLI/CLI.hpp>
#include <iostream>

#include "trackmpc/trackmpc.hpp"

int main(int argc, char** argv) {
  CLI::App app{"trackmpc: tracking MPC and multicopter trajectory generation"};
  app.set_version_flag("--version", std::string(trackmpc::version()));
  app.require_subcommand(0, 1);
  CLI11_PARSE(app, argc, argv);
  std::cout << app.help();
  return 0;
}
