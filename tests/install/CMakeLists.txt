# `cmake --install` into a temporary prefix, then a project outside the tree builds and runs
# against it with find_package(PoleSLAM) and with pkg-config (run_downstream.cmake). Needs the
# whole build (the install rules cover every installed target).
find_program(POLESLAM_PKG_CONFIG NAMES pkg-config pkgconf REQUIRED)
set(_flags "")
if(POLESLAM_SANITIZE)
  set(_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install_downstream
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/downstream-work
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DGENERATOR=${CMAKE_GENERATOR}
    -DC_SOURCES=${PROJECT_SOURCE_DIR}/tests/platform/capi -DCC=${CMAKE_C_COMPILER}
    -DCXX=${CMAKE_CXX_COMPILER} -DCXX_FLAGS=${_flags} -DPKG_CONFIG=${POLESLAM_PKG_CONFIG}
    -DLIBDIR=${CMAKE_INSTALL_LIBDIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_downstream.cmake)
set_tests_properties(install_downstream PROPERTIES TIMEOUT 300 LABELS install)
