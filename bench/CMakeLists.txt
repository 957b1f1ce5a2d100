# Benchmarks: every bench/*.cpp is its own executable bench_<name>. Not run by ctest.
find_package(benchmark REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
file(GLOB TRACKMPC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${TRACKMPC_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE trackmpc::trackmpc benchmark::benchmark
    nlohmann_json::nlohmann_json CLI11::CLI11 trackmpc_warnings)
  target_include_directories(bench_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(bench_${name} PRIVATE
    TRACKMPC_SHARED_DIR="${TRACKMPC_SHARED_DIR}" TRACKMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
