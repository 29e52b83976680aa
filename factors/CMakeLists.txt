add_library(dclipse_factors
  factor.cc
  noise_model.cc
  ceres_cost.cc
  prior.cc
  global_position.cc
  altitude.cc
  range_to_anchor.cc
  inter_robot_range.cc
  bias_random_walk.cc
  relative_motion.cc)
add_library(dclipse::factors ALIAS dclipse_factors)
target_link_libraries(dclipse_factors PUBLIC dclipse::lie)
