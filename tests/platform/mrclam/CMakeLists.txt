poleslam_add_test(NAME test_mrclam SOURCES test_dataset.cpp test_stats.cpp LIBS poleslam_mrclam)
