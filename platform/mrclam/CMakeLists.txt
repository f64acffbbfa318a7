# platform/mrclam: the UTIAS MRCLAM data set as PoleSLAM log records, and the noise statistics
# measured from it (docs/mrclam.md). Host tooling.
# The adapter's filter settings are the shipped YAML file, embedded at configure time so the
# adapter works without any file on disk (single source of truth: mrclam_dataset1.yaml).
set(_yaml ${CMAKE_CURRENT_SOURCE_DIR}/mrclam_dataset1.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_yaml})
file(READ ${_yaml} POLESLAM_MRCLAM_DATASET1_YAML)
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/generated/mrclam/settings_embedded.hpp)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/settings_embedded.hpp.in ${_gen} @ONLY)

add_library(poleslam_mrclam STATIC src/dataset.cpp src/row_file.cpp src/start_pose.cpp
  src/stats.cpp)
target_include_directories(poleslam_mrclam
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(poleslam_mrclam PUBLIC poleslam_logio poleslam_estimator poleslam_eval
  PRIVATE poleslam_units yaml-cpp poleslam_warnings)
