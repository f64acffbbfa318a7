poleslam_add_test(NAME test_eval SOURCES test_score.cpp test_dead_reckoning.cpp
  LIBS poleslam_eval)
