poleslam_add_test(NAME test_logio SOURCES test_log.cpp test_sim_log.cpp test_tum.cpp
  LIBS poleslam_logio poleslam_sim)
