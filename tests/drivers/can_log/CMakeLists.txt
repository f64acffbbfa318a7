poleslam_add_test(NAME test_can_log SOURCES test_candump.cpp test_replay_can_bus.cpp
  LIBS poleslam_can)
# Interop with the can-utils binaries (log2asc / asc2log); skipped where they are not installed.
poleslam_add_test(NAME test_can_log_canutils SOURCES test_canutils_interop.cpp LIBS poleslam_can)
