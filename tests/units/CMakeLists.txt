# units/: the shared angle constants and wrap_angle (header-only; also built in POLESLAM_CORE_ONLY).
poleslam_add_test(NAME test_units SOURCES test_angle.cpp LIBS poleslam_units)
