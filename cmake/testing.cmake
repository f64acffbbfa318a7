# poleslam_add_test(NAME name SOURCES a.cpp ... LIBS lib ... [LABELS l ...])
# One doctest executable per room; ctest runs it and reports its cases.
function(poleslam_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES} ${PROJECT_SOURCE_DIR}/tests/test_main.cpp)
  set_target_properties(${T_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} poleslam_units doctest::doctest poleslam_warnings)
  target_include_directories(${T_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${T_NAME} PRIVATE
    POLESLAM_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    POLESLAM_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  add_test(NAME ${T_NAME} COMMAND ${T_NAME} --no-version)
  set_tests_properties(${T_NAME} PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)
  if(T_LABELS)
    set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()
