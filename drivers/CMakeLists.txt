# Each subfolder holding a CMakeLists.txt is one room; rooms add themselves.
poleslam_add_rooms()
