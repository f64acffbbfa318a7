poleslam_add_test(NAME test_pipeline SOURCES test_slam_runner.cpp
  LIBS poleslam_pipeline poleslam_eval poleslam_mrclam)
