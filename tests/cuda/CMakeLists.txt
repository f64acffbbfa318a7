# CUDA backend tests (added only when CUDA is built). Without a GPU the GPU cases call
# request_skip() and the executable exits 77 (ctest: Skipped).
poleslam_add_test(NAME test_cuda_filter SOURCES test_cuda_filter.cpp
  LIBS poleslam_cuda poleslam_estimator LABELS cuda)
target_include_directories(test_cuda_filter PRIVATE ${PROJECT_SOURCE_DIR}/platform/bench)
poleslam_add_test(NAME test_cuda_localizer SOURCES test_cuda_localizer.cpp
  LIBS poleslam_cuda poleslam_estimator LABELS cuda)
# The 1,000-step run over the default simulated world needs the simulator (not in CORE_ONLY
# builds).
if(TARGET poleslam_sim AND TARGET poleslam_pipeline)
  poleslam_add_test(NAME test_cuda_sim_parity SOURCES test_cuda_sim_parity.cpp
    LIBS poleslam_cuda poleslam_estimator poleslam_pipeline poleslam_sim LABELS cuda)
endif()
