# platform/eval: scoring against ground truth and the SVG plot (docs/scoring.md).
add_library(poleslam_eval STATIC src/score.cpp src/svg_plot.cpp src/dead_reckoning.cpp)
target_include_directories(poleslam_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poleslam_eval PUBLIC poleslam_estimator PRIVATE poleslam_units poleslam_warnings)
