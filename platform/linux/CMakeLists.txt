# platform/linux: the only code that makes system calls (serial, TCP, SocketCAN, pty, clocks).
file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(poleslam_platform_linux STATIC ${_src})
target_include_directories(poleslam_platform_linux PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(poleslam_platform_linux PUBLIC poleslam_hal
  PRIVATE Threads::Threads $<BUILD_INTERFACE:poleslam_warnings>)
poleslam_install_room(TARGET poleslam_platform_linux NAME platform_linux
  HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
