# platform/capi: the C ABI as shared libraries for C callers and LabVIEW's Call Library Function
# Node: libpoleslam.so (poleslam/poleslam.h, handle-based) and libpoleslam_thesis.so (the thesis's
# init/SLAM/withoutMeasurements/freeP, poleslam/poleslam_thesis.h). Both are built from one
# session layer; only the C symbols are exported (-fvisibility=hidden, version scripts), and
# symbols bind inside the library (-Bsymbolic), so a host's own `init` cannot capture ours.
# Configured after the library rooms (platform/CMakeLists.txt): it sets their PIC property.
add_library(poleslam_capi_core STATIC src/session.cpp)
target_include_directories(poleslam_capi_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(poleslam_capi_core PUBLIC poleslam_estimator poleslam_bench
  PRIVATE poleslam_mapio poleslam_warnings)

set(_src_poleslam src/poleslam_c.cpp)
set(_src_poleslam_thesis src/poleslam_thesis.cpp)
foreach(_lib poleslam poleslam_thesis)
  set(_t ${_lib}_shared)
  add_library(${_t} SHARED ${_src_${_lib}})
  set_target_properties(${_t} PROPERTIES OUTPUT_NAME ${_lib}
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
    C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
    LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${_lib}.map)
  target_link_libraries(${_t} PRIVATE poleslam_capi_core poleslam_mapio poleslam_units
    poleslam_warnings)
  target_include_directories(${_t} INTERFACE
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_options(${_t} PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/${_lib}.map
    -Wl,-Bsymbolic -Wl,--as-needed)
  # Every symbol resolved at link time; not with clang's sanitizers, whose runtime a shared
  # object leaves to the executable (the fuzz preset).
  if(NOT (POLESLAM_FUZZ OR (POLESLAM_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")))
    target_link_options(${_t} PRIVATE -Wl,--no-undefined)
  endif()
  set_target_properties(${_t} PROPERTIES EXPORT_NAME ${_lib})
  install(TARGETS ${_t} EXPORT PoleSLAMTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endforeach()
install(FILES include/poleslam/poleslam.h include/poleslam/poleslam_thesis.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/poleslam)
# Everything linked into the shared objects must be position independent.
foreach(_dep poleslam_capi_core poleslam_mapio poleslam_bench poleslam_platform_linux)
  set_target_properties(${_dep} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endforeach()
