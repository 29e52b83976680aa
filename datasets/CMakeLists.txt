add_library(dclipse_datasets csv.cc miluv.cc sim2d.cc sim2d_models.cc sim3d.cc sim3d_models.cc)
add_library(dclipse::datasets ALIAS dclipse_datasets)
target_include_directories(dclipse_datasets PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dclipse_datasets PUBLIC dclipse::filters dclipse_options PRIVATE yaml-cpp)
