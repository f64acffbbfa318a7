# Estimator tests: the filter core here; subfolders (reflector/, ...) add their own executables.
poleslam_add_rooms()
file(GLOB _core CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
list(FILTER _core EXCLUDE REGEX "test_allocations.cpp$")
if(_core)
  # Eigen: the double-precision oracle of test_landmark_ekf.cpp.
  poleslam_add_test(NAME test_estimator SOURCES ${_core} LIBS poleslam_estimator Eigen3::Eigen)
endif()
# Replaces global operator new/malloc counting: its own executable.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_allocations.cpp)
  poleslam_add_test(NAME test_estimator_allocations SOURCES test_allocations.cpp LIBS poleslam_estimator)
endif()
# The AVX2 update's object must define no symbol the linker could merge with the baseline's
# (an AVX2 copy of an inline function would then run on CPUs without AVX2).
if(TARGET poleslam_estimator_avx2)
  add_test(NAME estimator_isa_symbols
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} "-DOBJECTS=$<TARGET_OBJECTS:poleslam_estimator_avx2>"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/check_isa_symbols.cmake)
endif()
