# cmake -DBUILD_DIR=... -DWORK_DIR=... -DSOURCE_DIR=... -DC_SOURCES=... -DGENERATOR=... -DCC=...
#       -DCXX=... [-DCXX_FLAGS=...] -DPKG_CONFIG=... -DLIBDIR=lib -P run_downstream.cmake
#
# 1. `cmake --install BUILD_DIR --prefix WORK_DIR/prefix` (a fresh temporary prefix);
# 2. builds SOURCE_DIR/downstream with find_package(PoleSLAM) against that prefix alone: the C++
#    program on the static libraries and the C programs (C_SOURCES) on the C libraries; runs the
#    C++ program and the handle-API C program;
# 3. the same sources with pkg-config alone: poleslam-cpp, poleslam (C), poleslam-thesis.
# Fails (FATAL_ERROR) naming the step that went wrong.
foreach(_v BUILD_DIR WORK_DIR SOURCE_DIR C_SOURCES GENERATOR CC CXX PKG_CONFIG LIBDIR)
  if(NOT DEFINED ${_v})
    message(FATAL_ERROR "run_downstream.cmake: -D${_v}=... missing")
  endif()
endforeach()
set(_prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

run_step("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${_prefix})
foreach(_f ${LIBDIR}/cmake/PoleSLAM/PoleSLAMConfig.cmake
           ${LIBDIR}/cmake/PoleSLAM/PoleSLAMConfigVersion.cmake
           ${LIBDIR}/pkgconfig/poleslam.pc ${LIBDIR}/pkgconfig/poleslam-cpp.pc
           ${LIBDIR}/pkgconfig/poleslam-thesis.pc ${LIBDIR}/libpoleslam.so
           ${LIBDIR}/libpoleslam_thesis.so include/poleslam/poleslam.h
           include/poleslam/poleslam_thesis.h
           include/poleslam/estimator/filter.hpp include/poleslam/hal/status.hpp)
  if(NOT EXISTS ${_prefix}/${_f})
    message(FATAL_ERROR "install: ${_f} missing under ${_prefix}")
  endif()
endforeach()

# find_package: only the temporary prefix, never this source or build tree.
run_step("configure downstream (find_package)" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/downstream
  -B ${WORK_DIR}/cmake-build -G ${GENERATOR} -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_C_COMPILER=${CC}
  "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}" "-DCMAKE_C_FLAGS=${CXX_FLAGS}" -DCMAKE_PREFIX_PATH=${_prefix}
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DPOLESLAM_C_SOURCES=${C_SOURCES})
run_step("build downstream (find_package)" ${CMAKE_COMMAND} --build ${WORK_DIR}/cmake-build)
run_step("run downstream (find_package)" ${WORK_DIR}/cmake-build/downstream)
message(STATUS "find_package: ${step_output}")
run_step("run handle_api (find_package)" ${WORK_DIR}/cmake-build/handle_api ${WORK_DIR})
message(STATUS "find_package: ${step_output}")

# pkg-config: PKG_CONFIG_LIBDIR replaces the default search path, so only this prefix is seen.
function(pc_flags module out)
  run_step("pkg-config --cflags --libs ${module}" ${CMAKE_COMMAND} -E env
    PKG_CONFIG_LIBDIR=${_prefix}/${LIBDIR}/pkgconfig ${PKG_CONFIG} --cflags --libs ${module})
  string(STRIP "${step_output}" _pc)
  separate_arguments(_pc UNIX_COMMAND "${_pc}")
  set(${out} ${_pc} PARENT_SCOPE)
endfunction()
separate_arguments(_extra UNIX_COMMAND "${CXX_FLAGS}")
pc_flags(poleslam-cpp _cpp)
run_step("compile downstream (pkg-config poleslam-cpp)" ${CXX} -std=c++17 ${_extra}
  ${SOURCE_DIR}/downstream/main.cpp ${_cpp} -o ${WORK_DIR}/downstream_pc)
run_step("run downstream (pkg-config)" ${WORK_DIR}/downstream_pc)
message(STATUS "pkg-config: ${step_output}")
pc_flags(poleslam _c)
run_step("compile handle_api (pkg-config poleslam)" ${CC} -std=c99 -D_POSIX_C_SOURCE=200809L
  ${_extra} ${C_SOURCES}/handle_api.c ${_c} -lm -o ${WORK_DIR}/handle_api_pc)
run_step("run handle_api (pkg-config)" ${CMAKE_COMMAND} -E env
  LD_LIBRARY_PATH=${_prefix}/${LIBDIR} ${WORK_DIR}/handle_api_pc ${WORK_DIR})
message(STATUS "pkg-config: ${step_output}")
pc_flags(poleslam-thesis _thesis)
run_step("compile thesis_run (pkg-config poleslam-thesis)" ${CC} -std=c99
  -D_POSIX_C_SOURCE=200809L ${_extra} ${C_SOURCES}/thesis_run.c ${_thesis} -lm
  -o ${WORK_DIR}/thesis_run_pc)
