# Proves the layering test can fail: runs cmake/check_layering.cmake on fixture/, a small tree
# with deliberate upward includes, and passes only if the checker exits non-zero and names
# exactly the planted violations (file:line), and nothing in the files that are fine.
#   cmake -DCHECKER=<check_layering.cmake> -DFIXTURE=<fixture> -P expect_violations.cmake
set(expected
  "src/gui: folder 'gui' is not a layer"
  "include/trackmpc/core/upward.hpp:3: layer 'core' includes \"trackmpc/mpc/tracking_mpc.hpp\""
  "src/core/unknown.cpp:2: layer 'core' includes \"trackmpc/gui/window.hpp\" ('gui' is not a layer)"
  "src/model/private.cpp:2: layer 'model' includes \"sets/sets_detail.hpp\" (layer 'sets')"
  "src/qp/relative.cpp:4: layer 'qp' includes \"../mpc/common.hpp\" (layer 'mpc')"
  "src/sets/umbrella.cpp:1: layer 'sets' includes \"trackmpc/trackmpc.hpp\""
  "src/sets/umbrella.cpp:2: layer 'sets' includes \"trackmpc/io.hpp\" (layer 'io')")
execute_process(COMMAND ${CMAKE_COMMAND} -DROOT=${FIXTURE} -P ${CHECKER}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
message("${out}")
set(failures "")
if(rc EQUAL 0)
  list(APPEND failures "the checker exited 0 on a tree with upward includes")
endif()
foreach(e IN LISTS expected)
  string(FIND "${out}" "${e}" at)
  if(at EQUAL -1)
    list(APPEND failures "not reported: ${e}")
  endif()
endforeach()
foreach(fine src/mpc/fine.cpp include/trackmpc/mpc/fine.hpp src/io/all.cpp)
  string(FIND "${out}" "${fine}" at)
  if(NOT at EQUAL -1)
    list(APPEND failures "reported an allowed include in ${fine}")
  endif()
endforeach()
string(REGEX MATCHALL "\n[^\n]*: (layer|folder) '" lines "\n${out}")
list(LENGTH lines reported)
list(LENGTH expected wanted)
if(NOT reported EQUAL wanted)
  list(APPEND failures "${reported} violations reported, ${wanted} planted")
endif()
if(failures)
  string(REPLACE ";" "\n  " failures "${failures}")
  message(FATAL_ERROR "layering checker self-test failed:\n  ${failures}")
endif()
message("layering checker self-test: all ${wanted} planted violations reported, exit code ${rc}")
