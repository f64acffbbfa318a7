# drivers/can_log: can-utils `candump -l` log lines (parse/format) and a replaying hal::CanBus.
add_library(poleslam_can STATIC
  src/candump.cpp
  src/replay_can_bus.cpp)
target_include_directories(poleslam_can PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(poleslam_can PUBLIC poleslam_hal PRIVATE $<BUILD_INTERFACE:poleslam_warnings>)
poleslam_install_room(TARGET poleslam_can NAME can_log HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
