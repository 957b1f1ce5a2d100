find_package(GTest REQUIRED CONFIG)
include(GoogleTest)

# Test helpers shared by every layer: heap-allocation counter, random problems, paths.
add_library(trackmpc_test_support STATIC support/alloc_counter.cpp)
target_include_directories(trackmpc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trackmpc_test_support PUBLIC trackmpc::core GTest::gtest GTest::gtest_main)
target_compile_definitions(trackmpc_test_support PUBLIC
  TRACKMPC_SHARED_DIR="${TRACKMPC_SHARED_DIR}"
  TRACKMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# One executable per layer: tests/<layer>/*.cpp -> test_<layer>, linking only trackmpc::<layer>
# (and the layers below it), so each layer's tests show what it needs. Tests that exercise a
# layer together with higher ones say so here; a folder that is not a layer links everything.
set(TRACKMPC_TEST_ALSO_estimation mpc sim)  # offset-free MPC of the CSTR, closed loop
file(GLOB TRACKMPC_TEST_LAYERS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${TRACKMPC_TEST_LAYERS})
  get_filename_component(layer ${dir} NAME)
  if(NOT IS_DIRECTORY ${dir} OR layer STREQUAL "support" OR layer STREQUAL "consumer"
     OR layer STREQUAL "python" OR layer STREQUAL "layering")
    continue()
  endif()
  file(GLOB layer_sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(NOT layer_sources)
    continue()
  endif()
  add_executable(test_${layer} ${layer_sources})
  if(layer IN_LIST TRACKMPC_LAYERS)
    set(test_layers ${layer} ${TRACKMPC_TEST_ALSO_${layer}})
    list(TRANSFORM test_layers PREPEND trackmpc:: OUTPUT_VARIABLE test_libraries)
  else()
    set(test_libraries trackmpc::trackmpc)
  endif()
  target_link_libraries(test_${layer} PRIVATE ${test_libraries} trackmpc_test_support
    trackmpc_warnings)
  target_include_directories(test_${layer} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  gtest_discover_tests(test_${layer} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${layer})
endforeach()

# Python tests (pytest from Debian, run with Debian's interpreter).
if(TRACKMPC_BUILD_PYTHON AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python)
  add_test(NAME python_tests
    COMMAND ${TRACKMPC_PYTHON} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/python
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;TRACKMPC_BUILD_DIR=${PROJECT_BINARY_DIR};TRACKMPC_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    LABELS python)
endif()

# A consumer project built against the installed package (find_package(trackmpc CONFIG)).
add_test(NAME consumer_install
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer_test
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(consumer_install PROPERTIES LABELS install)

# The README's C++ quick start, extracted from README.md (its first ```cpp block) at configure
# time, compiled and run: it closes the loop and exits non-zero unless it converged.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/README.md)
file(READ ${PROJECT_SOURCE_DIR}/README.md TRACKMPC_README)
string(REGEX MATCH "```cpp\n([^`]*)```" TRACKMPC_README_CPP "${TRACKMPC_README}")
if(NOT CMAKE_MATCH_1)
  message(FATAL_ERROR "README.md: no ```cpp quick start block found")
endif()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/readme_quickstart.cpp "${CMAKE_MATCH_1}")
add_executable(readme_quickstart ${CMAKE_CURRENT_BINARY_DIR}/readme_quickstart.cpp)
target_link_libraries(readme_quickstart PRIVATE trackmpc::trackmpc trackmpc_warnings)
add_test(NAME readme_quickstart_cpp COMMAND readme_quickstart)
set_tests_properties(readme_quickstart_cpp PROPERTIES LABELS readme)

# The layering test: no file of a layer includes a layer that cmake/layers.cmake does not let
# it use; and, to show it can fail, the same checker on a fixture tree with planted upward
# includes must report each of them (file:line) and exit non-zero.
add_test(NAME layering
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_layering.cmake)
add_test(NAME layering_catches_upward_include
  COMMAND ${CMAKE_COMMAND} -DCHECKER=${PROJECT_SOURCE_DIR}/cmake/check_layering.cmake
    -DFIXTURE=${CMAKE_CURRENT_SOURCE_DIR}/layering/fixture
    -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/expect_violations.cmake)
set_tests_properties(layering layering_catches_upward_include PROPERTIES LABELS layering)

# The bad-input suite (tests/bad_input/cases.py, docs/bad_input.md): one ctest entry per case,
# bad_input.<id>, each running the trackmpc binary (or a Python snippet, or the plotter) on one
# bad input and checking the exit code, the message (key, line) and that nothing is left behind.
# Without the Python module only the command-line cases are registered.
if(TRACKMPC_BUILD_APPS)
  set(bad_input_dir ${CMAKE_CURRENT_SOURCE_DIR}/bad_input)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
    ${bad_input_dir}/cases.py ${bad_input_dir}/bad_input.py)
  set(bad_input_python ${TRACKMPC_PYTHON})
  if(NOT bad_input_python)
    set(bad_input_python /usr/bin/python3)  # the runner itself needs only the standard library
  endif()
  set(bad_input_list --list)
  if(NOT TRACKMPC_BUILD_PYTHON)
    list(APPEND bad_input_list --no-python)
  endif()
  execute_process(COMMAND ${bad_input_python} ${bad_input_dir}/bad_input.py ${bad_input_list}
    OUTPUT_VARIABLE bad_input_ids RESULT_VARIABLE bad_input_rc)
  if(NOT bad_input_rc EQUAL 0)
    message(FATAL_ERROR "tests/bad_input/bad_input.py --list failed (${bad_input_rc})")
  endif()
  string(REPLACE "\n" ";" bad_input_ids "${bad_input_ids}")
  foreach(id ${bad_input_ids})
    add_test(NAME bad_input.${id} COMMAND ${bad_input_python} ${bad_input_dir}/bad_input.py ${id})
    set_tests_properties(bad_input.${id} PROPERTIES LABELS bad_input TIMEOUT 120
      ENVIRONMENT "TRACKMPC_BUILD_DIR=${PROJECT_BINARY_DIR};TRACKMPC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
