# platform/emulators: device emulators for host testing (SICK LMS2xx on a pty, SICK CoLa A/B
# on loopback TCP, and others' files). Every src/*.cpp is part of the library.
file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(poleslam_emulators STATIC ${_src})
target_include_directories(poleslam_emulators PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poleslam_emulators PUBLIC poleslam_hal poleslam_units poleslam_platform_linux
  Threads::Threads PRIVATE poleslam_warnings)
# Protocol parts the emulators speak (added by the driver rooms when present).
foreach(_lib poleslam_sick)
  if(TARGET ${_lib})
    target_link_libraries(poleslam_emulators PUBLIC ${_lib})
  endif()
endforeach()
# The simulator room is configured after this one (alphabetical); link it by name when it is
# there so sim_scan_source.hpp (header-only adapter) can be used by tests and the CLI.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/../sim/CMakeLists.txt)
  target_link_libraries(poleslam_emulators PUBLIC poleslam_sim)
endif()
