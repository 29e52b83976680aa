dclipse_add_test(ekf_test
  SOURCES chi_square_test.cc covariance_propagation_test.cc ekf_test.cc batch_test.cc
          factor_graph_test.cc marginal_covariance_test.cc normal_equations_test.cc
          selected_inversion_test.cc
          small_products_test.cc sparse_ldlt_test.cc
  LIBS dclipse::filters)
dclipse_add_test(motion_test
  SOURCES unicycle_test.cc imu_test.cc preintegration_test.cc relative_motion_test.cc
          monte_carlo_test.cc
  LIBS dclipse::filters)
dclipse_add_test(consistency_test
  SOURCES se2_consistency_test.cc imu_consistency_test.cc
  LIBS dclipse::filters dclipse::experiments)
