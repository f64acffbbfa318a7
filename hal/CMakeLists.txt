# hal: interfaces and plain data types only. Depends on nothing.
add_library(poleslam_hal INTERFACE)
target_include_directories(poleslam_hal INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(poleslam_hal INTERFACE cxx_std_17)
poleslam_install_room(TARGET poleslam_hal NAME hal HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
