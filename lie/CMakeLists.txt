add_library(dclipse_lie composite.cc ceres_manifold.cc matrix_checks.cc)
add_library(dclipse::lie ALIAS dclipse_lie)
target_include_directories(dclipse_lie PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dclipse_lie PUBLIC Eigen3::Eigen Ceres::ceres dclipse_options)
