# platform/mapio: pole maps on disk (docs/map_format.md): versioned, checksummed (zlib's CRC-32),
# written atomically through platform/linux.
find_package(ZLIB REQUIRED)
add_library(poleslam_mapio STATIC src/map_file.cpp)
target_include_directories(poleslam_mapio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poleslam_mapio PUBLIC poleslam_estimator
  PRIVATE poleslam_platform_linux ZLIB::ZLIB poleslam_warnings)
set_target_properties(poleslam_mapio PROPERTIES POSITION_INDEPENDENT_CODE ON)
