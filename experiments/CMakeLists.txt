add_library(dclipse_experiments metrics.cc)
add_library(dclipse::experiments ALIAS dclipse_experiments)
target_include_directories(dclipse_experiments PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dclipse_experiments PUBLIC Eigen3::Eigen dclipse_options)
