# A project outside PoleSLAM's tree, built only against an installed PoleSLAM (run_downstream.cmake
# installs into a temporary prefix and points CMAKE_PREFIX_PATH at it): a C++ program on the
# static libraries, and the C programs of tests/platform/capi on the shared C libraries.
cmake_minimum_required(VERSION 3.20)
project(poleslam_downstream LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_C_STANDARD 99)
find_package(PoleSLAM 0.1 REQUIRED)
add_executable(downstream main.cpp)
target_link_libraries(downstream PRIVATE PoleSLAM::estimator PoleSLAM::can_encoder)
add_executable(handle_api ${POLESLAM_C_SOURCES}/handle_api.c)
target_link_libraries(handle_api PRIVATE PoleSLAM::poleslam m)
add_executable(thesis_run ${POLESLAM_C_SOURCES}/thesis_run.c)
target_link_libraries(thesis_run PRIVATE PoleSLAM::poleslam_thesis m)
target_compile_definitions(handle_api PRIVATE _POSIX_C_SOURCE=200809L)
target_compile_definitions(thesis_run PRIVATE _POSIX_C_SOURCE=200809L)
