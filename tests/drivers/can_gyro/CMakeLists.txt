poleslam_add_test(NAME test_can_gyro
  SOURCES test_gyro_decoder.cpp test_can_yaw_rate_sensor.cpp
  LIBS poleslam_can_gyro poleslam_wheel_encoder)
