# Warnings are errors in our own code; -ffast-math is never used, and floating-point
# contraction is pinned so CPU results do not change with the compiler's mood
# (determinism contract, docs/determinism.md).
add_library(poleslam_warnings INTERFACE)
target_compile_options(poleslam_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Werror -Wshadow
    -fno-fast-math -fno-associative-math -ffp-contract=off>
  $<$<COMPILE_LANGUAGE:CUDA>:-Werror=all-warnings
    -Xcompiler=-Wall,-Wextra,-Werror,-fno-fast-math,-ffp-contract=off>)
