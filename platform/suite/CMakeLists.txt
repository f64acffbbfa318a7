# platform/suite: the unseen-world suite (docs/eval.md): both simulators behind one source,
# one run through pipeline::SlamRunner, suite files, parallel evaluation, goals and reports.
add_library(poleslam_suite STATIC src/world_source.cpp src/run.cpp src/suite_file.cpp
  src/evaluate.cpp)
target_include_directories(poleslam_suite PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poleslam_suite
  PUBLIC poleslam_sim poleslam_estimator poleslam_logio nlohmann_json::nlohmann_json
  PRIVATE poleslam_pipeline poleslam_eval poleslam_settings poleslam_units Threads::Threads
    poleslam_warnings)
