# cuda: the CUDA backend (the only room that includes CUDA headers). The SLAM filter's kernels in
# one .cu file and the localiser's weighing in another (kept small: CI compiles them on 2 cores
# without a GPU); the host classes are plain C++ over the CUDA runtime API.
add_library(poleslam_cuda STATIC
  src/filter_kernels.cu
  src/loc_kernels.cu
  src/loc_weigher_cuda.cpp
  src/particle_filter_cuda.cpp)
target_include_directories(poleslam_cuda PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The public header is plain C++: the CUDA runtime is a link-only dependency, and static, so the
# libraries and programs load on a machine without the CUDA runtime (the driver is looked up at
# run time: no GPU means cuda_device_available() says so).
target_link_libraries(poleslam_cuda PUBLIC poleslam_estimator
  PRIVATE CUDA::cudart_static $<BUILD_INTERFACE:poleslam_warnings>)
# -fmad=false: no fused multiply-add contraction, as the host builds use -ffp-contract=off, so the
# per-particle maths rounds exactly as on the CPU backend (bit parity, tests/cuda/parity.hpp).
target_compile_options(poleslam_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
set_target_properties(poleslam_cuda PROPERTIES CUDA_SEPARABLE_COMPILATION OFF
  POSITION_INDEPENDENT_CODE ON)
poleslam_install_room(TARGET poleslam_cuda NAME cuda HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
