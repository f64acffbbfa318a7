# drivers/can_gyro: CANopen-style yaw-rate sensor (gyro) decoder + hal::YawRateSensor adapter and a
# bus tap to share the wheel encoders' CAN bus (hal only).
add_library(poleslam_can_gyro STATIC
  src/gyro_decoder.cpp
  src/can_gyro.cpp)
target_include_directories(poleslam_can_gyro PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(poleslam_can_gyro PUBLIC poleslam_hal poleslam_canopen PRIVATE $<BUILD_INTERFACE:poleslam_warnings>)
poleslam_install_room(TARGET poleslam_can_gyro NAME can_gyro HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
