add_library(dclipse_filters unicycle.cc imu.cc preintegration.cc)
add_library(dclipse::filters ALIAS dclipse_filters)
target_link_libraries(dclipse_filters PUBLIC dclipse::factors)
