# cmake -DBUILD_DIR=... -DWORK_DIR=... -DSOURCE_DIR=... -DGENERATOR=... -DCXX=... [-DCXX_FLAGS=...]
#       -DPKG_CONFIG=... -DLIBDIR=lib -P run_downstream.cmake
#
# 1. `cmake --install BUILD_DIR --prefix WORK_DIR/prefix` (a fresh temporary prefix);
# 2. builds SOURCE_DIR/downstream with find_package(PoleSLAM) against that prefix alone, runs it;
# 3. compiles the same source with `pkg-config --cflags --libs poleslam` alone, runs it.
# Fails (FATAL_ERROR) naming the step that went wrong.
foreach(_v BUILD_DIR WORK_DIR SOURCE_DIR GENERATOR CXX PKG_CONFIG LIBDIR)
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
           ${LIBDIR}/pkgconfig/poleslam.pc
           include/poleslam/estimator/filter.hpp include/poleslam/hal/status.hpp)
  if(NOT EXISTS ${_prefix}/${_f})
    message(FATAL_ERROR "install: ${_f} missing under ${_prefix}")
  endif()
endforeach()

# find_package: only the temporary prefix, never this source or build tree.
run_step("configure downstream (find_package)" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/downstream
  -B ${WORK_DIR}/cmake-build -G ${GENERATOR} -DCMAKE_CXX_COMPILER=${CXX}
  "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}" -DCMAKE_PREFIX_PATH=${_prefix} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
run_step("build downstream (find_package)" ${CMAKE_COMMAND} --build ${WORK_DIR}/cmake-build)
run_step("run downstream (find_package)" ${WORK_DIR}/cmake-build/downstream)
message(STATUS "find_package: ${step_output}")

# pkg-config: PKG_CONFIG_LIBDIR replaces the default search path, so only this prefix is seen.
run_step("pkg-config --cflags --libs poleslam" ${CMAKE_COMMAND} -E env
  PKG_CONFIG_LIBDIR=${_prefix}/${LIBDIR}/pkgconfig ${PKG_CONFIG} --cflags --libs poleslam)
string(STRIP "${step_output}" _pc)
separate_arguments(_pc UNIX_COMMAND "${_pc}")
separate_arguments(_extra UNIX_COMMAND "${CXX_FLAGS}")
run_step("compile downstream (pkg-config)" ${CXX} -std=c++17 ${_extra}
  ${SOURCE_DIR}/downstream/main.cpp ${_pc} -o ${WORK_DIR}/downstream_pc)
run_step("run downstream (pkg-config)" ${WORK_DIR}/downstream_pc)
message(STATUS "pkg-config: ${step_output}")
