# build/bin/poleslam: every cmd_*.cpp in this folder is one subcommand.
file(GLOB _cmds CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(poleslam main.cpp report.cpp trajectory_out.cpp localise.cpp ${_cmds})
target_link_libraries(poleslam PRIVATE poleslam_warnings CLI11::CLI11 nlohmann_json::nlohmann_json
  Threads::Threads)
# Link whichever rooms exist (each room is optional while the product grows).
foreach(_lib poleslam_estimator poleslam_hal poleslam_sim poleslam_logio poleslam_eval
             poleslam_mrclam poleslam_sick poleslam_can poleslam_wheel_encoder poleslam_platform_linux
             poleslam_emulators poleslam_modbus poleslam_bench poleslam_pipeline poleslam_suite
             poleslam_cuda poleslam_settings poleslam_mapio)
  if(TARGET ${_lib})
    target_link_libraries(poleslam PRIVATE ${_lib})
  endif()
endforeach()
install(TARGETS poleslam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# `poleslam hil` is the PLC: a libmodbus client.
target_link_libraries(poleslam PRIVATE PkgConfig::MODBUS)
# hil runs build/bin/poleslamd: build it along.
if(TARGET poleslamd)
  add_dependencies(poleslam poleslamd)
endif()
