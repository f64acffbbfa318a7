poleslam_add_test(NAME test_eval SOURCES test_score.cpp LIBS poleslam_eval)
