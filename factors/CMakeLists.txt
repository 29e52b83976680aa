add_library(dclipse_factors noise_model.cc ceres_cost.cc relative_motion.cc)
add_library(dclipse::factors ALIAS dclipse_factors)
target_link_libraries(dclipse_factors PUBLIC dclipse::lie)
