# cmake -DNM=nm -DOBJECTS=a.o;b.o -P check_isa_symbols.cmake
# Fails if an instruction-set object defines a weak or unique symbol (an inline function with
# external linkage), or does not define its update_range_* entry point (then nm saw nothing).
if(NOT NM OR NOT OBJECTS)
  message(FATAL_ERROR "usage: cmake -DNM=<nm> -DOBJECTS=<objects> -P check_isa_symbols.cmake")
endif()
foreach(obj IN LISTS OBJECTS)
  execute_process(COMMAND ${NM} --defined-only ${obj} OUTPUT_VARIABLE out RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${NM} failed on ${obj}")
  endif()
  string(REGEX MATCHALL "[^\n]+ [WVuvw] [^\n]+" shared "${out}")
  if(shared)
    string(REPLACE ";" "\n  " shared "${shared}")
    message(FATAL_ERROR "${obj} defines symbols the linker may merge with the baseline "
                        "build's (define POLESLAM_HD_LOCAL first):\n  ${shared}")
  endif()
  if(NOT out MATCHES " T [^\n]*update_range_")
    message(FATAL_ERROR "${obj}: no update_range_* entry point found")
  endif()
  message(STATUS "${obj}: entry point present, no mergeable symbols")
endforeach()
