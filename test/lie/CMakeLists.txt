dclipse_add_test(lie_test
  SOURCES group_test.cc coefficients_test.cc composite_test.cc ceres_manifold_test.cc
          matrix_checks_test.cc inline_vector_test.cc
  LIBS dclipse::lie)
