# Warnings are errors in our own code; -ffast-math is never used, and floating-point
# contraction is pinned so CPU results do not change with the compiler's mood
# (determinism contract, docs/determinism.md). -fno-math-errno (after -fno-fast-math, which
# would reset it) lets sqrtf vectorise: errno is never read and results do not change.
# -fno-trapping-math (also after it) lets loops with float comparisons feeding selects
# vectorise (the fastslam1 pair evaluation): nothing enables FP traps or reads the exception
# flags, and every operation still rounds as IEEE says, so results do not change either.
add_library(poleslam_warnings INTERFACE)
target_compile_options(poleslam_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Werror -Wshadow
    -fno-fast-math -fno-associative-math -ffp-contract=off -fno-math-errno
    -fno-trapping-math>
  $<$<COMPILE_LANGUAGE:CUDA>:-Werror=all-warnings
    -Xcompiler=-Wall,-Wextra,-Werror,-fno-fast-math,-ffp-contract=off>)
