poleslam_add_test(NAME test_runtime SOURCES test_runtime.cpp LIBS poleslam_runtime)
# Replaces global operator new/malloc counting: its own executable.
poleslam_add_test(NAME test_runtime_allocations SOURCES test_runtime_allocations.cpp
  LIBS poleslam_runtime poleslam_estimator)
