dclipse_add_test(factors_test
  SOURCES noise_model_test.cc pose_test.cc prior_test.cc position_test.cc range_test.cc
  LIBS dclipse::factors)
