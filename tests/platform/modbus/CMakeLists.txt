# Modbus TCP pose server tests. All sockets are on 127.0.0.1 with kernel-chosen ports.
set(_libs poleslam_modbus poleslam_platform_linux PkgConfig::MODBUS)
poleslam_add_test(NAME test_modbus_map SOURCES test_modbus_map.cpp LIBS ${_libs})
poleslam_add_test(NAME test_modbus_server SOURCES test_modbus_server.cpp LIBS ${_libs})
# Own executable: skips (exit 77) when Debian's mbpoll is not installed.
poleslam_add_test(NAME test_modbus_mbpoll SOURCES test_modbus_mbpoll.cpp LIBS ${_libs})
foreach(_t test_modbus_map test_modbus_server test_modbus_mbpoll)
  set_tests_properties(${_t} PROPERTIES TIMEOUT 120 LABELS modbus)
endforeach()
# End to end through the CLI (`poleslam modbus-serve`), when the CLI is part of the build.
if(TARGET poleslam)
  poleslam_add_test(NAME test_modbus_serve_cli SOURCES test_modbus_serve_cli.cpp
    LIBS ${_libs} nlohmann_json::nlohmann_json)
  target_compile_definitions(test_modbus_serve_cli PRIVATE
    POLESLAM_CLI_PATH="$<TARGET_FILE:poleslam>")
  add_dependencies(test_modbus_serve_cli poleslam)
  set_tests_properties(test_modbus_serve_cli PROPERTIES TIMEOUT 120 LABELS modbus)
endif()
