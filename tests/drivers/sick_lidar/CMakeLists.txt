poleslam_add_test(NAME test_sick_lidar
  SOURCES test_lms2xx.cpp test_cola.cpp test_cola_noise.cpp test_real_telegrams.cpp test_adapters.cpp
  LIBS poleslam_sick poleslam_emulators)
