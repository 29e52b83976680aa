add_executable(lie_benchmark lie_benchmark.cc)
target_link_libraries(lie_benchmark PRIVATE dclipse::lie benchmark::benchmark dclipse_options)
