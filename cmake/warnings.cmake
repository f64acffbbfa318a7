# Warnings are errors in our own code; -ffast-math is never used, and floating-point
# contraction is pinned so CPU results do not change with the compiler's mood
# (determinism contract, docs/determinism.md). -fno-math-errno (after -fno-fast-math, which
# would reset it) lets sqrtf vectorise: errno is never read and results do not change.
add_library(poleslam_warnings INTERFACE)
target_compile_options(poleslam_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Werror -Wshadow
    -fno-fast-math -fno-associative-math -ffp-contract=off -fno-math-errno>
  $<$<COMPILE_LANGUAGE:CUDA>:-Werror=all-warnings
    -Xcompiler=-Wall,-Wextra,-Werror,-fno-fast-math,-ffp-contract=off>)
