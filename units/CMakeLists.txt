# units: angle constants and wrap_angle shared by every room (header-only, no dependency), so the
# drivers, host tools and the estimator's kernels all use one definition.
add_library(poleslam_units INTERFACE)
target_include_directories(poleslam_units INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(poleslam_units INTERFACE cxx_std_17)
poleslam_install_room(TARGET poleslam_units NAME units HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
