dclipse_add_test(ekf_test SOURCES chi_square_test.cc ekf_test.cc batch_test.cc LIBS dclipse::filters)
