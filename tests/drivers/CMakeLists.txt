# tests/drivers: one subfolder per driver room (each with its own CMakeLists.txt).
file(GLOB _rooms LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _rooms)
foreach(_room IN LISTS _rooms)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_room} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_room}/CMakeLists.txt)
    add_subdirectory(${_room})
  endif()
endforeach()
