#include "demos.hpp"

#include <algorithm>

namespace trackmpc::apps {
namespace {
std::vector<Demo>& registry() {
  static std::vector<Demo> demos;
  return demos;
}
}  // namespace

bool register_demo(Demo demo) {
  registry().push_back(std::move(demo));
  return true;
}

std::vector<Demo> registered_demos() {
  std::vector<Demo> demos = registry();
  std::sort(demos.begin(), demos.end(), [](const Demo& a, const Demo& b) {
    return a.order != b.order ? a.order < b.order : a.name < b.name;
  });
  return demos;
}

}  // namespace trackmpc::apps
