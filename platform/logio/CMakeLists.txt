# platform/logio: the text log format (docs/log_format.md). No external dependencies; uses the
# estimator's plain input types (estimator/types.hpp) so a read scan feeds the filter directly.
add_library(poleslam_logio STATIC src/log.cpp src/tum.cpp)
target_include_directories(poleslam_logio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poleslam_logio PUBLIC poleslam_estimator PRIVATE poleslam_warnings)
