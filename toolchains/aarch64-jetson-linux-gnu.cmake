# Cross toolchain for NVIDIA Jetson (Orin, aarch64, JetPack 6 / CUDA 12+).
# Declarative only: hardening and warnings live in presets and cmake/.
if(POLESLAM_JETSON_TOOLCHAIN_INCLUDED)
  return()
endif()
set(POLESLAM_JETSON_TOOLCHAIN_INCLUDED TRUE)

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(JETSON_SYSROOT "$ENV{JETSON_SYSROOT}" CACHE PATH "Root file system copied from the Jetson")
# Without a sysroot: the arm64 -dev packages unpacked by .ci/install_cross_deps.sh (the jetson
# preset points here); libc and libstdc++ come with Debian's cross compiler.
set(JETSON_DEPS_ROOT "$ENV{JETSON_DEPS_ROOT}" CACHE PATH "arm64 packages unpacked with dpkg -x")
# try_compile projects read this file again: without these they would reset pkg-config's
# (process-wide) environment to the no-sysroot case.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES JETSON_SYSROOT JETSON_DEPS_ROOT)
find_program(CMAKE_C_COMPILER NAMES aarch64-linux-gnu-gcc REQUIRED)
find_program(CMAKE_CXX_COMPILER NAMES aarch64-linux-gnu-g++ REQUIRED)
set(CMAKE_CUDA_HOST_COMPILER ${CMAKE_CXX_COMPILER})
if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
  set(CMAKE_CUDA_ARCHITECTURES 87)  # Orin
endif()

if(JETSON_SYSROOT)
  set(CMAKE_SYSROOT ${JETSON_SYSROOT})
  list(APPEND CMAKE_FIND_ROOT_PATH ${JETSON_SYSROOT})
  if(EXISTS ${JETSON_SYSROOT}/usr/local/cuda)
    list(APPEND CMAKE_FIND_ROOT_PATH ${JETSON_SYSROOT}/usr/local/cuda)
  endif()
endif()
# pkg-config must read the target's .pc files, never the build host's: the sysroot's, the
# unpacked packages' (their .pc files say prefix=/usr: PKG_CONFIG_SYSROOT_DIR re-roots them), or
# the aarch64 multiarch folder of the build host. Set in the environment because FindPkgConfig
# runs the plain pkg-config binary.
if(JETSON_SYSROOT)
  set(_pc_root "${JETSON_SYSROOT}")
elseif(JETSON_DEPS_ROOT AND EXISTS "${JETSON_DEPS_ROOT}/usr")
  set(_pc_root "${JETSON_DEPS_ROOT}")
  list(APPEND CMAKE_PREFIX_PATH "${JETSON_DEPS_ROOT}/usr")
else()
  set(_pc_root "")
endif()
if(_pc_root)
  set(ENV{PKG_CONFIG_SYSROOT_DIR} "${_pc_root}")
endif()
set(ENV{PKG_CONFIG_LIBDIR}
  "${_pc_root}/usr/lib/aarch64-linux-gnu/pkgconfig:${_pc_root}/usr/lib/pkgconfig:${_pc_root}/usr/share/pkgconfig")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,-z,relro,-z,now")
