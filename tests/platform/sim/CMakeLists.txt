poleslam_add_test(NAME test_sim SOURCES test_simulator.cpp test_feature_simulator.cpp LIBS poleslam_sim)
target_compile_definitions(test_sim PRIVATE
  POLESLAM_SIM_WORLDS_DIR="${PROJECT_SOURCE_DIR}/platform/sim/worlds")
