add_library(dclipse_filters batch.cc chi_square.cc covariance_propagation.cc ekf.cc factor_graph.cc imu.cc
            normal_equations.cc preintegration.cc selected_inversion.cc small_products.cc sparse_ldlt.cc
            unicycle.cc)
add_library(dclipse::filters ALIAS dclipse_filters)
target_link_libraries(dclipse_filters PUBLIC dclipse::factors glog::glog
                      PRIVATE dclipse_suitesparse_amd)
