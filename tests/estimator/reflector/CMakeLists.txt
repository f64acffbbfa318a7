# Reflector extraction on constructed scans (estimator only: also runs in POLESLAM_CORE_ONLY).
poleslam_add_test(NAME test_reflector_extraction SOURCES test_reflector_extraction.cpp
  LIBS poleslam_estimator)
# The simulator's raw scans through extraction (host build only: needs poleslam_sim).
if(TARGET poleslam_sim)
  poleslam_add_test(NAME test_reflector_on_sim SOURCES test_reflector_on_sim.cpp
    LIBS poleslam_estimator poleslam_sim)
  target_compile_definitions(test_reflector_on_sim PRIVATE
    POLESLAM_SUITE_DIR="${PROJECT_SOURCE_DIR}/platform/sim/suite")
endif()
