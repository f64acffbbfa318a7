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
# A third, independent simulator on one of Tim Bailey's FastSLAM worlds (python3; skipped without).
add_test(NAME bailey_loop2
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/bailey_loop2.sh $<TARGET_FILE:poleslam> ${PROJECT_SOURCE_DIR}
    ${CMAKE_CURRENT_BINARY_DIR}/bailey-work)
set_tests_properties(bailey_loop2 PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS accuracy)
