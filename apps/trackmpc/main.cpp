// The trackmpc command-line tool: a thin client of the public API.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "demos.hpp"
#include "trackmpc/trackmpc.hpp"

int main(int argc, char** argv) {
  CLI::App app{"trackmpc: tracking MPC and multicopter trajectory generation"};
  app.set_version_flag("--version", std::string(trackmpc::version()));
  app.require_subcommand(1);

  auto* demo = app.add_subcommand("demo", "Run the seed's scenarios end to end, writing into --out");
  std::string out_dir = "out";
  std::vector<std::string> only;
  bool list = false;
  demo->add_option("--out", out_dir, "output directory")->capture_default_str();
  demo->add_option("--only", only, "run only these demos (names from --list)");
  demo->add_flag("--list", list, "list the demos and exit");

  CLI11_PARSE(app, argc, argv);

  if (demo->parsed()) {
    const auto demos = trackmpc::apps::registered_demos();
    if (list) {
      for (const auto& d : demos) std::cout << d.name << "\t" << d.description << "\n";
      return 0;
    }
    int failures = 0;
    for (const auto& d : demos) {
      if (!only.empty() && std::find(only.begin(), only.end(), d.name) == only.end()) continue;
      const std::filesystem::path dir = std::filesystem::path(out_dir) / d.name;
      std::filesystem::create_directories(dir);
      std::cout << "== " << d.name << ": " << d.description << "\n";
      int rc = 1;
      try {
        rc = d.run(dir, std::cout);
      } catch (const std::exception& e) {
        std::cerr << "demo " << d.name << " failed: " << e.what() << "\n";
      }
      if (rc != 0) ++failures;
    }
    return failures == 0 ? 0 : 1;
  }
  return 0;
}
