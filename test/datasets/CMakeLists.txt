dclipse_add_test(datasets_test SOURCES sim2d_test.cc LIBS dclipse::datasets dclipse::factors)
