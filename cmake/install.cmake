# `cmake --install`: libraries, public headers, the CMake package (find_package(PoleSLAM) with
# PoleSLAM:: imported targets), pkg-config files and the programs.
#
# Layout under the prefix (GNUInstallDirs):
#   include/poleslam/<room>/...      C++ headers of every installed room ("estimator/filter.hpp")
#   lib/libpoleslam_*.a              the C++ libraries (static, position independent)
#   lib/cmake/PoleSLAM/              PoleSLAMConfig.cmake, ...Version.cmake, ...Targets.cmake
#   lib/pkgconfig/poleslam.pc        pkg-config, relocatable (paths relative to the .pc file)
#   bin/                             the programs
# Everything is relative to the prefix, so `cmake --install build --prefix DIR` works for any DIR
# (the downstream test installs into a temporary one).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(POLESLAM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/PoleSLAM)
# C++ headers go one level down so that generic room names (hal/, platform/) do not land in
# /usr/include itself; consumers get -I<prefix>/include/poleslam from the targets or the .pc.
set(POLESLAM_INSTALL_CXX_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/poleslam)

# poleslam_install_room(TARGET t NAME exported_name [HEADERS dir])
# Installs library target t as PoleSLAM::<exported_name>, and the headers under dir (a room's
# include/ folder) into include/poleslam/. The room's own CMakeLists must give its build-tree
# include directory as $<BUILD_INTERFACE:...> and link build-only helpers (poleslam_warnings) as
# $<BUILD_INTERFACE:...> so that the exported target names nothing outside the prefix.
function(poleslam_install_room)
  cmake_parse_arguments(R "" "TARGET;NAME;HEADERS" "" ${ARGN})
  set_target_properties(${R_TARGET} PROPERTIES EXPORT_NAME ${R_NAME})
  get_target_property(_type ${R_TARGET} TYPE)
  if(_type STREQUAL "STATIC_LIBRARY")
    # Static archives end up in consumers' shared objects too (the C ABI libraries).
    set_target_properties(${R_TARGET} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
  target_include_directories(${R_TARGET} INTERFACE
    $<INSTALL_INTERFACE:${POLESLAM_INSTALL_CXX_INCLUDEDIR}>)
  install(TARGETS ${R_TARGET} EXPORT PoleSLAMTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  if(R_HEADERS)
    install(DIRECTORY ${R_HEADERS}/ DESTINATION ${POLESLAM_INSTALL_CXX_INCLUDEDIR}
      FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
  endif()
endfunction()

# Called once at the end of the top-level CMakeLists, after every room has registered.
function(poleslam_install_package)
  install(EXPORT PoleSLAMTargets NAMESPACE PoleSLAM:: DESTINATION ${POLESLAM_INSTALL_CMAKEDIR})
  set(POLESLAM_CONFIG_HAVE_CUDA ${POLESLAM_HAVE_CUDA})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/PoleSLAMConfig.cmake.in
    ${PROJECT_BINARY_DIR}/generated/PoleSLAMConfig.cmake
    INSTALL_DESTINATION ${POLESLAM_INSTALL_CMAKEDIR})
  # 0.x: a minor version may break the interface.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/generated/PoleSLAMConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/generated/PoleSLAMConfig.cmake
                ${PROJECT_BINARY_DIR}/generated/PoleSLAMConfigVersion.cmake
          DESTINATION ${POLESLAM_INSTALL_CMAKEDIR})

  # pkg-config: prefix relative to the .pc file's folder (pkg-config's ${pcfiledir}), so the
  # installed tree can be moved.
  file(RELATIVE_PATH _up /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
  string(REGEX REPLACE "/$" "" _up "${_up}")
  set(POLESLAM_PC_PREFIX "\${pcfiledir}/${_up}")
  set(POLESLAM_PC_CAPACITY
    "-DPOLESLAM_MAX_LANDMARKS=${POLESLAM_MAX_LANDMARKS} -DPOLESLAM_MAX_OBSERVATIONS=${POLESLAM_MAX_OBSERVATIONS}")
  file(GLOB _pcs ${PROJECT_SOURCE_DIR}/cmake/pkgconfig/*.pc.in)
  foreach(_pc IN LISTS _pcs)
    get_filename_component(_name ${_pc} NAME_WLE)
    configure_file(${_pc} ${PROJECT_BINARY_DIR}/generated/pkgconfig/${_name} @ONLY)
    install(FILES ${PROJECT_BINARY_DIR}/generated/pkgconfig/${_name}
      DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
  endforeach()
endfunction()
