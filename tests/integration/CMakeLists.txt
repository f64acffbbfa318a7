# End-to-end tests: simulator -> extraction -> filter -> scoring, golden trace, CLI contract.
poleslam_add_test(NAME test_accuracy SOURCES test_accuracy.cpp
  LIBS poleslam_sim poleslam_pipeline poleslam_estimator poleslam_eval LABELS accuracy)
poleslam_add_test(NAME test_localisation SOURCES test_localisation.cpp
  LIBS poleslam_sim poleslam_pipeline poleslam_estimator poleslam_eval poleslam_mapio
  LABELS accuracy)
poleslam_add_test(NAME test_suite_short SOURCES test_suite_short.cpp LIBS poleslam_suite
  LABELS accuracy)
target_compile_definitions(test_suite_short PRIVATE
  POLESLAM_SUITE_DIR="${PROJECT_SOURCE_DIR}/platform/sim/suite")
poleslam_add_test(NAME test_golden SOURCES test_golden.cpp
  LIBS poleslam_logio poleslam_pipeline poleslam_estimator)
poleslam_add_test(NAME test_cli SOURCES test_cli.cpp
  LIBS poleslam_logio poleslam_estimator nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE POLESLAM_CLI_PATH="$<TARGET_FILE:poleslam>"
  POLESLAM_SUITE_DIR="${PROJECT_SOURCE_DIR}/platform/sim/suite")
add_dependencies(test_cli poleslam)
poleslam_add_test(NAME test_mrclam_cli SOURCES test_mrclam_cli.cpp
  LIBS poleslam_logio nlohmann_json::nlohmann_json)
target_compile_definitions(test_mrclam_cli PRIVATE POLESLAM_CLI_PATH="$<TARGET_FILE:poleslam>")
add_dependencies(test_mrclam_cli poleslam)
