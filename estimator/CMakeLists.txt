# estimator: the deterministic fixed-memory filter. No OS, no hal, no exceptions.
file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(poleslam_estimator STATIC ${_src})
target_include_directories(poleslam_estimator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(poleslam_estimator PUBLIC
  POLESLAM_MAX_LANDMARKS=${POLESLAM_MAX_LANDMARKS}
  POLESLAM_MAX_OBSERVATIONS=${POLESLAM_MAX_OBSERVATIONS})
target_link_libraries(poleslam_estimator
  PUBLIC Eigen3::Eigen poleslam_random123
  PRIVATE poleslam_warnings Threads::Threads)
# The per-particle loops are written to vectorise; -O3 lets GCC do it (no fast-math: results
# stay IEEE and deterministic).
target_compile_options(poleslam_estimator PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O3>)
