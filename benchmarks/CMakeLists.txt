add_executable(lie_benchmark lie_benchmark.cc)
target_link_libraries(lie_benchmark PRIVATE dclipse::lie benchmark::benchmark dclipse_options)

add_executable(ekf_benchmark ekf_benchmark.cc)
target_link_libraries(ekf_benchmark PRIVATE dclipse::filters benchmark::benchmark dclipse_options)

add_executable(consensus_benchmark consensus_benchmark.cc)
target_link_libraries(consensus_benchmark PRIVATE dclipse::consensus benchmark::benchmark
                                                  dclipse_options)

add_executable(experiment_benchmark experiment_benchmark.cc)
target_link_libraries(experiment_benchmark PRIVATE dclipse::experiments benchmark::benchmark
                                                   dclipse_options)
