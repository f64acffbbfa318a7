poleslam_add_test(NAME test_can_encoder
  SOURCES test_encoder_decoder.cpp test_can_wheel_encoder.cpp
  LIBS poleslam_wheel_encoder)
