# tests/fakes: header-only fakes shared by every test of code that uses a device (clock, byte
# stream, CAN bus, range scanner, wheel encoder). This executable checks the timing contract the
# other tests rely on.
poleslam_add_test(NAME test_fakes SOURCES test_fakes.cpp LIBS poleslam_hal)
