# One subfolder per room, mirroring the source tree; each adds its own doctest executables.
# POLESLAM_CORE_ONLY (GPU machine) builds only the estimator and cuda tests.
set(_skip fuzz)
if(POLESLAM_CORE_ONLY)
  list(APPEND _skip drivers fakes hal install integration platform)
endif()
if(NOT POLESLAM_HAVE_CUDA)
  list(APPEND _skip cuda)
endif()
poleslam_add_rooms(EXCLUDE ${_skip})
