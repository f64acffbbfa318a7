poleslam_add_test(NAME test_suite SOURCES test_suite.cpp LIBS poleslam_suite poleslam_logio)
target_compile_definitions(test_suite PRIVATE
  POLESLAM_SUITE_DIR="${PROJECT_SOURCE_DIR}/platform/sim/suite")
