# The C ABI from C: programs that see only poleslam/poleslam*.h and the shared libraries.
# handle_api: the handle API's contract. thesis_run: a simulated run of the default world through
# the thesis's entry points in the thesis's units, scored against the truth (fixture: the log
# `poleslam sim --write-log` writes).
foreach(_prog handle_api thesis_run)
  add_executable(${_prog} ${_prog}.c)
  set_target_properties(${_prog} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests
    C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_options(${_prog} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  target_compile_definitions(${_prog} PRIVATE _POSIX_C_SOURCE=200809L)
endforeach()
target_link_libraries(handle_api PRIVATE poleslam_shared m)
target_link_libraries(thesis_run PRIVATE poleslam_thesis_shared m)

add_test(NAME capi_handle_api COMMAND handle_api ${CMAKE_CURRENT_BINARY_DIR})
set(_log ${CMAKE_CURRENT_BINARY_DIR}/lab_hall_seed1.log)
add_test(NAME capi_thesis_log COMMAND poleslam sim --seed 1 --particles 10 --write-log ${_log})
set_tests_properties(capi_thesis_log PROPERTIES FIXTURES_SETUP capi_thesis_log)
add_test(NAME capi_thesis_run COMMAND thesis_run ${_log} 1000 0.10)
set_tests_properties(capi_thesis_run PROPERTIES FIXTURES_REQUIRED capi_thesis_log LABELS accuracy)
