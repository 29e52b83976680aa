dclipse_add_test(experiments_test SOURCES metrics_test.cc LIBS dclipse::experiments)
