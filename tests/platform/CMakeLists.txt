# tests/platform: one subfolder per platform room (each with its own CMakeLists.txt).
poleslam_add_rooms()
