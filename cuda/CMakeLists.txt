# cuda: the CUDA backend (the only room that includes CUDA headers). Kernels in one .cu file
# (kept small: CI compiles it on 2 cores without a GPU); the host class is plain C++ over the
# CUDA runtime API.
add_library(poleslam_cuda STATIC
  src/filter_kernels.cu
  src/particle_filter_cuda.cpp)
target_include_directories(poleslam_cuda PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(poleslam_cuda PUBLIC poleslam_estimator CUDA::cudart PRIVATE poleslam_warnings)
# -fmad=false: no fused multiply-add contraction, as the host builds use -ffp-contract=off, so the
# per-particle maths rounds the same way in every inlined copy (and closer to the CPU backend).
# Eigen is on the estimator's public include path; its headers need these under nvcc.
target_compile_options(poleslam_cuda PRIVATE
  $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false --expt-relaxed-constexpr -diag-suppress=20012>)
set_target_properties(poleslam_cuda PROPERTIES CUDA_SEPARABLE_COMPILATION OFF
  POSITION_INDEPENDENT_CODE ON)
