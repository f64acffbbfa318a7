# Real pty / loopback TCP transports and the SICK device emulators (own executable: it skips
# where ptys or loopback sockets are unavailable).
set(_libs poleslam_sick poleslam_emulators poleslam_platform_linux)
if(EXISTS ${PROJECT_SOURCE_DIR}/platform/sim/CMakeLists.txt)
  list(APPEND _libs poleslam_sim)
endif()
poleslam_add_test(NAME test_sick_platform SOURCES test_sick_platform.cpp LIBS ${_libs})
if(EXISTS ${PROJECT_SOURCE_DIR}/platform/sim/CMakeLists.txt)
  target_compile_definitions(test_sick_platform PRIVATE POLESLAM_HAVE_SIM=1)
endif()

# The scan-dump subcommand on the real captures (exit codes and the JSON summary line).
if(TARGET poleslam)
  add_test(NAME sick_scan_dump_cola_b
    COMMAND poleslam scan-dump ${PROJECT_SOURCE_DIR}/tests/data/sick/lms111_first5_sSN_cola_b.bin --json)
  set_tests_properties(sick_scan_dump_cola_b PROPERTIES
    PASS_REGULAR_EXPRESSION "\"protocol\":\"cola-b\",\"rejected\":0,\"scans\":5,\"scans_dropped\":0")
  add_test(NAME sick_scan_dump_cola_a
    COMMAND poleslam scan-dump ${PROJECT_SOURCE_DIR}/tests/data/sick/tim571_osgar_cola_a_lmdscandata.txt --json)
  set_tests_properties(sick_scan_dump_cola_a PROPERTIES
    PASS_REGULAR_EXPRESSION "\"beam_count\":811.*\"protocol\":\"cola-a\"")
  add_test(NAME sick_scan_dump_missing_file
    COMMAND poleslam scan-dump ${PROJECT_SOURCE_DIR}/tests/data/sick/no_such_capture.bin --json)
  set_tests_properties(sick_scan_dump_missing_file PROPERTIES WILL_FAIL TRUE)
  add_test(NAME sick_scan_dump_no_telegrams
    COMMAND poleslam scan-dump ${PROJECT_SOURCE_DIR}/tests/data/sick/lms111_host_commands_cola_b.bin)
  set_tests_properties(sick_scan_dump_no_telegrams PROPERTIES WILL_FAIL TRUE)
endif()
if(TARGET poleslam)
  add_test(NAME sick_scan_dump_lms2xx
    COMMAND poleslam scan-dump ${PROJECT_SOURCE_DIR}/tests/data/sick/lms2xx_synthetic_ack_a0_b0.bin --json)
  set_tests_properties(sick_scan_dump_lms2xx PROPERTIES
    PASS_REGULAR_EXPRESSION "\"protocol\":\"lms2xx\",\"rejected\":0,\"scans\":1")
endif()
