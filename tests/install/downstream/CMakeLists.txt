# A project outside PoleSLAM's tree, built only against an installed PoleSLAM (run_downstream.cmake
# installs into a temporary prefix and points CMAKE_PREFIX_PATH at it).
cmake_minimum_required(VERSION 3.20)
project(poleslam_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(PoleSLAM 0.1 REQUIRED)
add_executable(downstream main.cpp)
target_link_libraries(downstream PRIVATE PoleSLAM::estimator PoleSLAM::can_encoder)
