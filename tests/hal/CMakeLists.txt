# Header self-sufficiency ("syntax check"): every public hal, units and estimator header compiles alone,
# so no header relies on what its includer happened to include first.
file(GLOB _hdrs ${PROJECT_SOURCE_DIR}/hal/include/hal/*.hpp
                ${PROJECT_SOURCE_DIR}/units/include/units/*.hpp
                ${PROJECT_SOURCE_DIR}/estimator/include/estimator/*.hpp)
set(_srcs)
foreach(_h IN LISTS _hdrs)
  get_filename_component(_name ${_h} NAME_WE)
  get_filename_component(_dir ${_h} DIRECTORY)
  get_filename_component(_room ${_dir} NAME)
  set(_src ${CMAKE_CURRENT_BINARY_DIR}/alone_${_room}_${_name}.cpp)
  file(CONFIGURE OUTPUT ${_src} CONTENT "#include \"${_room}/${_name}.hpp\"\n")
  list(APPEND _srcs ${_src})
endforeach()
add_library(header_syntax_check OBJECT ${_srcs})
target_link_libraries(header_syntax_check PRIVATE poleslam_hal poleslam_estimator poleslam_warnings)
