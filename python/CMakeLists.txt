# The Python module trackmpc._trackmpc; the pure-Python package (plotting, helpers) sits
# beside it in python/trackmpc and is copied into the build tree so that
# PYTHONPATH=build/python makes `import trackmpc` work without installing.
file(GLOB TRACKMPC_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no link-time optimisation of the module (it doubled the build time on 2 cores).
pybind11_add_module(_trackmpc NO_EXTRAS ${TRACKMPC_PY_SOURCES})
target_link_libraries(_trackmpc PRIVATE trackmpc::trackmpc)
set_target_properties(_trackmpc PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/trackmpc
  INSTALL_RPATH "$ORIGIN/../../..")

file(GLOB_RECURSE TRACKMPC_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/trackmpc/*.py)
set(py_outputs)
foreach(f ${TRACKMPC_PY_FILES})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${f})
  add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/${rel}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${CMAKE_CURRENT_BINARY_DIR}/${rel}
    DEPENDS ${f})
  list(APPEND py_outputs ${CMAKE_CURRENT_BINARY_DIR}/${rel})
endforeach()
add_custom_target(trackmpc_python_files ALL DEPENDS ${py_outputs})
add_dependencies(_trackmpc trackmpc_python_files)

# Installed as a regular package into the interpreter's platform-specific site directory.
set(TRACKMPC_PY_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages" CACHE STRING
    "Where `cmake --install` puts the trackmpc Python package (relative to the prefix)")
install(TARGETS _trackmpc LIBRARY DESTINATION ${TRACKMPC_PY_INSTALL_DIR}/trackmpc)
install(DIRECTORY trackmpc/ DESTINATION ${TRACKMPC_PY_INSTALL_DIR}/trackmpc
        FILES_MATCHING PATTERN "*.py")
