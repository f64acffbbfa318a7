# platform/modbus: the Modbus TCP pose server (libmodbus), register map in docs/modbus.md.
# Headers live in include/modbus_server/ (not modbus/, which is libmodbus' own include folder).
add_library(poleslam_modbus STATIC src/register_map.cpp src/pose_server.cpp)
target_include_directories(poleslam_modbus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poleslam_modbus
  PUBLIC poleslam_hal
  PRIVATE poleslam_platform_linux PkgConfig::MODBUS Threads::Threads poleslam_warnings)

# Benchmark (not a test): publish-period jitter at 100 Hz while 50 clients churn.
add_executable(modbus_jitter_bench bench/modbus_jitter_bench.cpp)
target_link_libraries(modbus_jitter_bench PRIVATE poleslam_modbus PkgConfig::MODBUS
  Threads::Threads poleslam_warnings)
