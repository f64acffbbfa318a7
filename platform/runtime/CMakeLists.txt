# platform/runtime: the fixed-memory estimation loop every entry point shares (runtime.hpp).
add_library(poleslam_runtime STATIC src/runtime.cpp)
target_include_directories(poleslam_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poleslam_runtime PUBLIC poleslam_estimator poleslam_hal PRIVATE poleslam_warnings)
set_target_properties(poleslam_runtime PROPERTIES POSITION_INDEPENDENT_CODE ON)
