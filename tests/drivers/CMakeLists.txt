# tests/drivers: one subfolder per driver room (each with its own CMakeLists.txt).
poleslam_add_rooms()
