# platform/pipeline: inputs -> filter steps -> recorded estimates (sim, replay, daemon).
add_library(poleslam_pipeline STATIC src/slam_runner.cpp src/sim_setup.cpp)
target_include_directories(poleslam_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poleslam_pipeline PUBLIC poleslam_estimator poleslam_eval poleslam_hal poleslam_sim
  poleslam_runtime
  PRIVATE poleslam_warnings)
