dclipse_add_test(motion_test
  SOURCES unicycle_test.cc imu_test.cc preintegration_test.cc relative_motion_test.cc
          monte_carlo_test.cc
  LIBS dclipse::filters)
