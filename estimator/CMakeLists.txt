# estimator: the deterministic fixed-memory filter. No OS, no hal, no exceptions.
file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(poleslam_estimator STATIC ${_src} src/isa/update_baseline.cpp)
target_include_directories(poleslam_estimator PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_definitions(poleslam_estimator PUBLIC
  POLESLAM_MAX_LANDMARKS=${POLESLAM_MAX_LANDMARKS}
  POLESLAM_MAX_OBSERVATIONS=${POLESLAM_MAX_OBSERVATIONS})
# The public interface carries only what the public headers include (units/ in angle.hpp and
# hd.hpp, Random123 in rng.hpp); Eigen is a test oracle (tests/estimator), not a dependency of
# the filter, so it does not reach cuda/'s nvcc flags. Installed, the headers' Random123 comes
# from PoleSLAMConfig.cmake's PoleSLAM::random123.
target_link_libraries(poleslam_estimator
  PUBLIC poleslam_units
    $<BUILD_INTERFACE:poleslam_random123> $<INSTALL_INTERFACE:PoleSLAM::random123>
  PRIVATE $<BUILD_INTERFACE:poleslam_warnings> Threads::Threads)
# The per-particle loops are written to vectorise; -O3 lets GCC do it (no fast-math: results
# stay IEEE and deterministic).
target_compile_options(poleslam_estimator PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O3>)

# The measurement-update loop once more for AVX2 (x86-64 hosts), picked at run time when the CPU
# has it (ParticleFilterCpu, CpuIsa): the same bits in fewer instructions. An object library so
# that only this file gets -mavx2, and so that a test can inspect its symbols.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND
   CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_library(poleslam_estimator_avx2 OBJECT src/isa/update_avx2.cpp)
  target_include_directories(poleslam_estimator_avx2 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_definitions(poleslam_estimator_avx2 PRIVATE
    POLESLAM_MAX_LANDMARKS=${POLESLAM_MAX_LANDMARKS}
    POLESLAM_MAX_OBSERVATIONS=${POLESLAM_MAX_OBSERVATIONS}
    POLESLAM_HAVE_AVX2_KERNELS=1)
  target_link_libraries(poleslam_estimator_avx2 PRIVATE poleslam_warnings poleslam_units
    poleslam_random123)
  target_compile_options(poleslam_estimator_avx2 PRIVATE -mavx2
    $<$<CONFIG:Release,RelWithDebInfo>:-O3>)
  # Position independent like the rest of the estimator (poleslam_install_room): its objects end
  # up in the C ABI's shared libraries.
  set_target_properties(poleslam_estimator_avx2 PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_sources(poleslam_estimator PRIVATE $<TARGET_OBJECTS:poleslam_estimator_avx2>)
  target_compile_definitions(poleslam_estimator PRIVATE POLESLAM_HAVE_AVX2_KERNELS=1)
endif()

poleslam_install_room(TARGET poleslam_estimator NAME estimator
  HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
