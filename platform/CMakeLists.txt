# platform: Linux glue, host tools and the composition roots.
# Library rooms first (any order), then the executables that compose them.
poleslam_add_rooms(EXCLUDE capi cli daemon)
foreach(_root capi cli daemon)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_root}/CMakeLists.txt)
    add_subdirectory(${_root})
  endif()
endforeach()
