# platform/bench: the filter benchmark shared by `poleslam bench` and the standalone
# `poleslam-bench` (built also in POLESLAM_CORE_ONLY mode on the GPU machine).
add_library(poleslam_bench STATIC bench_filter.cpp)
target_include_directories(poleslam_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(poleslam_bench PUBLIC poleslam_estimator PRIVATE poleslam_warnings)
if(TARGET poleslam_cuda)
  target_link_libraries(poleslam_bench PUBLIC poleslam_cuda)
  target_compile_definitions(poleslam_bench PUBLIC POLESLAM_HAVE_CUDA_BACKEND=1)
endif()
add_executable(poleslam-bench bench_main.cpp)
target_link_libraries(poleslam-bench PRIVATE poleslam_bench poleslam_warnings)
install(TARGETS poleslam-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
