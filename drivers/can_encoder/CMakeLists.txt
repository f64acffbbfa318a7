# drivers/can_encoder: CANopen-style wheel encoder decoder + hal::WheelEncoder adapter (hal only).
add_library(poleslam_wheel_encoder STATIC
  src/encoder_decoder.cpp
  src/can_wheel_encoder.cpp)
target_include_directories(poleslam_wheel_encoder PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(poleslam_wheel_encoder PUBLIC poleslam_hal poleslam_canopen PRIVATE poleslam_units $<BUILD_INTERFACE:poleslam_warnings>)
poleslam_install_room(TARGET poleslam_wheel_encoder NAME can_encoder HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
