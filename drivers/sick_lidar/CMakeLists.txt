# drivers/sick_lidar: SICK LMS2xx (serial binary) and CoLa A/B (Ethernet) protocol parts and
# device adapters over injected hal transports. Pure code: no system calls, no threads.
file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(poleslam_sick STATIC ${_src})
target_include_directories(poleslam_sick PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(poleslam_sick PUBLIC poleslam_hal PRIVATE poleslam_units $<BUILD_INTERFACE:poleslam_warnings>)
poleslam_install_room(TARGET poleslam_sick NAME sick_lidar HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
