# The CUDA backend is compiled whenever nvcc is present (CI has nvcc but no GPU); GPU tests
# then report skipped at run time, never passed.
set(POLESLAM_HAVE_CUDA OFF)
set(_poleslam_try_cuda ON)
if(POLESLAM_WITH_CUDA STREQUAL "OFF")
  set(_poleslam_try_cuda OFF)
elseif(CMAKE_CROSSCOMPILING AND POLESLAM_WITH_CUDA STREQUAL "AUTO")
  # The build host's nvcc targets the robot only with the target's CUDA libraries (JetPack:
  # usr/local/cuda/targets/aarch64-linux in the sysroot). Without them (a Debian multiarch cross
  # build, as in CI) the cross build is the non-CUDA part.
  find_path(POLESLAM_CUDA_TARGET_INCLUDE cuda_runtime.h
    PATHS /usr/local/cuda/targets/${CMAKE_SYSTEM_PROCESSOR}-linux/include NO_DEFAULT_PATH)
  if(NOT POLESLAM_CUDA_TARGET_INCLUDE)
    message(STATUS "PoleSLAM: no CUDA toolkit for ${CMAKE_SYSTEM_PROCESSOR}: cross build without CUDA")
    set(_poleslam_try_cuda OFF)
  endif()
endif()
if(_poleslam_try_cuda)
  include(CheckLanguage)
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      # Hopper (H100/H200) for the lab card, Orin (87) for Jetson robots.
      set(CMAKE_CUDA_ARCHITECTURES 90 87)
    endif()
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 17)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    find_package(CUDAToolkit REQUIRED)
    set(POLESLAM_HAVE_CUDA ON)
  elseif(POLESLAM_WITH_CUDA STREQUAL "ON")
    message(FATAL_ERROR "POLESLAM_WITH_CUDA=ON but no CUDA compiler was found")
  endif()
endif()
message(STATUS "PoleSLAM CUDA backend: ${POLESLAM_HAVE_CUDA}")
