# Emulator pieces that are not a device of their own (the device emulators are tested with
# their transports in tests/platform/sick and tests/platform/can).
poleslam_add_test(NAME test_byte_corruptor SOURCES test_byte_corruptor.cpp LIBS poleslam_emulators)
