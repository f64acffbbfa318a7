# platform/daemon: `poleslamd`, the robot daemon (docs/daemon.md). A composition root: the
# library holds the configuration reader and the loop (tested directly), main.cpp the process.
add_library(poleslam_daemon STATIC src/config.cpp src/daemon.cpp)
target_include_directories(poleslam_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poleslam_daemon
  PUBLIC poleslam_runtime poleslam_sick poleslam_wheel_encoder poleslam_can_gyro poleslam_modbus
         poleslam_estimator
         poleslam_mapio
  PRIVATE poleslam_settings poleslam_logio poleslam_platform_linux poleslam_bench
          poleslam_units nlohmann_json::nlohmann_json yaml-cpp poleslam_warnings)
add_executable(poleslamd src/main.cpp)
target_link_libraries(poleslamd PRIVATE poleslam_daemon Threads::Threads poleslam_warnings)
install(TARGETS poleslamd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
include(GNUInstallDirs)
configure_file(poleslamd.service.in ${CMAKE_CURRENT_BINARY_DIR}/poleslamd.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/poleslamd.service
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/systemd/system)
install(FILES poleslamd.example.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/poleslam)
# Soak benchmark (not a test): a million scan steps through the runtime on the simulator's beams.
if(TARGET poleslam_sim AND TARGET poleslam_pipeline)
  add_executable(poleslam-soak bench/soak.cpp)
  target_link_libraries(poleslam-soak PRIVATE poleslam_daemon poleslam_sim poleslam_pipeline
    poleslam_runtime poleslam_estimator poleslam_warnings)
  # The allocation tests' counting allocator (tests/fakes), shared rather than copied.
  target_include_directories(poleslam-soak PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endif()
