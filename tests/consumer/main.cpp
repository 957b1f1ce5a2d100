// Built against the installed package only: proves find_package(trackmpc CONFIG) works.
#include <trackmpc/trackmpc.hpp>

#include <iostream>

int main() {
  const trackmpc::Status s = trackmpc::Status::Ok;
  std::cout << "trackmpc " << trackmpc::version() << " status " << trackmpc::to_string(s) << "\n";
  return s == trackmpc::Status::Ok ? 0 : 1;
}
