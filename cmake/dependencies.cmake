# Every dependency comes from a Debian 12 package (scripts/install_deps.sh installs them).
# With POLESLAM_DEPS_ROOT the header-only ones are taken from an unpacked copy instead.
if(POLESLAM_DEPS_ROOT)
  list(PREPEND CMAKE_PREFIX_PATH ${POLESLAM_DEPS_ROOT}/usr)
  set(Eigen3_DIR ${POLESLAM_DEPS_ROOT}/usr/share/eigen3/cmake)
  set(doctest_DIR ${POLESLAM_DEPS_ROOT}/usr/lib/cmake/doctest)
endif()

find_path(RANDOM123_INCLUDE_DIR Random123/philox.h
  HINTS ${POLESLAM_DEPS_ROOT}/usr/include REQUIRED)
add_library(poleslam_random123 INTERFACE)
target_include_directories(poleslam_random123 SYSTEM INTERFACE ${RANDOM123_INCLUDE_DIR})

if(POLESLAM_BUILD_TESTS)
  find_package(doctest REQUIRED)
  # Only tests use Eigen (an oracle for the closed-form EKF); no library links it.
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
find_package(Threads REQUIRED)

if(NOT POLESLAM_CORE_ONLY)
  find_package(yaml-cpp REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
endif()
