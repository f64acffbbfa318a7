# SocketCAN frame I/O over its seqpacket substitute and the UDP transport (real local sockets).
poleslam_add_test(NAME test_can_transports SOURCES test_can_transports.cpp
  LIBS poleslam_platform_linux)
# Real AF_CAN (vcan0): its own executable, reported Skipped where the kernel has no AF_CAN.
poleslam_add_test(NAME test_socketcan_real SOURCES test_socketcan_real.cpp
  LIBS poleslam_platform_linux)
# Emulator -> decoder / UDP live path / candump replay, and the committed log.
poleslam_add_test(NAME test_can_emulator SOURCES test_can_emulator.cpp
  LIBS poleslam_emulators poleslam_wheel_encoder poleslam_can poleslam_platform_linux)
# With the foundation simulator: its encoder ticks through emulator and decoder.
if(TARGET poleslam_sim)
  poleslam_add_test(NAME test_can_sim SOURCES test_can_sim.cpp
    LIBS poleslam_sim poleslam_emulators poleslam_wheel_encoder)
endif()
