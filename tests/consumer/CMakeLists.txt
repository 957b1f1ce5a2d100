cmake_minimum_required(VERSION 3.18)
project(trackmpc_consumer LANGUAGES CXX)
find_package(trackmpc 0.1 REQUIRED CONFIG)
# The package does not pull in the scenario reader's dependencies: only io links yaml-cpp,
# privately, inside libtrackmpc_io.
if(TARGET yaml-cpp OR TARGET nlohmann_json::nlohmann_json)
  message(FATAL_ERROR "find_package(trackmpc) defined the yaml-cpp or nlohmann_json targets")
endif()
# Everything, as before the layers were split.
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE trackmpc::trackmpc)
# A user of the MPC alone: links trackmpc::mpc (and the layers below it), not io.
add_executable(consumer_mpc main_mpc.cpp)
target_link_libraries(consumer_mpc PRIVATE trackmpc::mpc)
