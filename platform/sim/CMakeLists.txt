# platform/sim: the 2D world simulator (host tooling; knows ground truth).
# The default world is the shipped YAML file, embedded at configure time so default_world()
# works without any file on disk (single source of truth: worlds/lab_hall.yaml).
set(_yaml ${CMAKE_CURRENT_SOURCE_DIR}/worlds/lab_hall.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_yaml})
file(READ ${_yaml} POLESLAM_LAB_HALL_YAML)
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/generated/sim/worlds_embedded.hpp)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/worlds_embedded.hpp.in ${_gen} @ONLY)

add_library(poleslam_sim STATIC src/simulator.cpp src/world_yaml.cpp src/yaml_fields.cpp
  src/feature_simulator.cpp)
target_include_directories(poleslam_sim
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(poleslam_sim PUBLIC poleslam_hal poleslam_units yaml-cpp
  PRIVATE poleslam_random123 poleslam_warnings)
