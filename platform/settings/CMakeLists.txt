# platform/settings: the filter settings table (estimator/config_table.hpp) as text for hosts:
# NAME=VALUE items, the `filter:` mapping of YAML files (sim, replay, the daemon), and the
# generated listing, YAML of defaults and docs/config.md.
add_library(poleslam_settings STATIC src/filter_settings.cpp)
target_include_directories(poleslam_settings PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poleslam_settings PUBLIC poleslam_estimator yaml-cpp PRIVATE poleslam_warnings)
