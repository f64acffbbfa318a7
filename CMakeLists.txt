# PoleSLAM: landmark SLAM firmware for reflective-pole navigation.
#
# Rooms and the one-way dependency rule (enforced by the target links below):
#   hal <- drivers            (drivers see only hal interfaces and types)
#   hal <- platform           (platform implements hal over Linux)
#   estimator <- cuda         (cuda runs estimator's __host__ __device__ maths)
#   everything <- platform/cli, platform/daemon (composition roots)
#   units <- everyone        (angle constants and wrap_angle, header-only)
# estimator depends on nothing but its own headers (and header-only Eigen/Random123).
cmake_minimum_required(VERSION 3.25)
project(poleslam VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Tools land in build/bin so the README's commands can name them.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(POLESLAM_BUILD_TESTS "Build the doctest suite" ON)
option(POLESLAM_CORE_ONLY
  "Build only estimator + cuda + bench + their tests, with header-only dependencies (GPU machine)" OFF)
set(POLESLAM_WITH_CUDA "AUTO" CACHE STRING "Build the CUDA backend: ON, OFF or AUTO (when nvcc is found)")
option(POLESLAM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(POLESLAM_FUZZ "Build libFuzzer targets (needs clang)" OFF)
set(POLESLAM_MAX_LANDMARKS 20 CACHE STRING "Landmark slots per particle (compile-time capacity, 1..64)")
set(POLESLAM_MAX_OBSERVATIONS 32 CACHE STRING "Observations per scan (compile-time capacity)")
# Header-only dependencies unpacked with `dpkg -x` for a machine without a package registry.
set(POLESLAM_DEPS_ROOT "" CACHE PATH "Prefix holding usr/include of unpacked Debian packages")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(warnings)
include(sanitizers)
include(dependencies)
include(cuda)
include(testing)
include(rooms)
include(install)
if(POLESLAM_FUZZ)
  # Instrument every library (not only the fuzz targets) so libFuzzer sees coverage inside the
  # parsers it drives; the targets add -fsanitize=fuzzer for the driver (tests/fuzz).
  # UBSan stops at its first finding (by default it prints and goes on, and libFuzzer would
  # never see it).
  add_compile_options(
    $<$<COMPILE_LANGUAGE:CXX>:-fsanitize=fuzzer-no-link,address,undefined>
    $<$<COMPILE_LANGUAGE:CXX>:-fno-sanitize-recover=undefined>)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined)
endif()

add_subdirectory(units)
add_subdirectory(estimator)
if(POLESLAM_HAVE_CUDA AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cuda/CMakeLists.txt)
  add_subdirectory(cuda)
endif()
if(POLESLAM_CORE_ONLY)
  add_subdirectory(platform/bench)
else()
  add_subdirectory(hal)
  add_subdirectory(drivers)
  add_subdirectory(platform)
endif()
if(POLESLAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
poleslam_install_package()
if(POLESLAM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "POLESLAM_FUZZ needs clang (preset fuzz)")
  endif()
  add_subdirectory(tests/fuzz)
endif()
