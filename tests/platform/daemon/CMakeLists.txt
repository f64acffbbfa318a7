# poleslamd: its configuration reader (library), the binary's exit codes on bad configurations,
# and hardware-in-the-loop runs (poleslam hil: the daemon as a separate process against the
# emulators over real OS transports).
if(NOT TARGET poleslam_daemon)
  return()
endif()
poleslam_add_test(NAME test_daemon_config SOURCES test_daemon_config.cpp LIBS poleslam_daemon)
target_compile_definitions(test_daemon_config PRIVATE
  POLESLAM_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/platform/daemon/poleslamd.example.yaml")
poleslam_add_test(NAME test_daemon_cli SOURCES test_daemon_cli.cpp LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(test_daemon_cli PRIVATE POLESLAMD_PATH="$<TARGET_FILE:poleslamd>")
add_dependencies(test_daemon_cli poleslamd)
if(TARGET poleslam)
  poleslam_add_test(NAME test_hil SOURCES test_hil.cpp LIBS nlohmann_json::nlohmann_json)
  target_compile_definitions(test_hil PRIVATE POLESLAM_CLI_PATH="$<TARGET_FILE:poleslam>"
    POLESLAMD_PATH="$<TARGET_FILE:poleslamd>"
    POLESLAM_GYRO_WORLD="${PROJECT_SOURCE_DIR}/tests/data/worlds/lab_hall_gyro.yaml")
  add_dependencies(test_hil poleslam poleslamd)
endif()
