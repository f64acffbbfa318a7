# drivers/canopen: header-only CiA 301 pieces the CANopen device decoders share (identifiers, NMT
# states, heartbeat frames, little-endian fields). hal only.
add_library(poleslam_canopen INTERFACE)
target_include_directories(poleslam_canopen INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(poleslam_canopen INTERFACE poleslam_hal)
poleslam_install_room(TARGET poleslam_canopen NAME canopen HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
