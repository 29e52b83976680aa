# The heap-allocation counter (heap_allocs.h), linked as objects so that its
# malloc interposes glibc's in every binary that links it.
add_library(dclipse_heap_allocs OBJECT heap_allocs.cc)
target_include_directories(dclipse_heap_allocs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dclipse_heap_allocs PUBLIC benchmark::benchmark PRIVATE dclipse_options)

add_executable(lie_benchmark lie_benchmark.cc)
target_link_libraries(lie_benchmark PRIVATE dclipse::lie dclipse_heap_allocs dclipse_options)

add_executable(ekf_benchmark ekf_benchmark.cc)
target_link_libraries(ekf_benchmark PRIVATE dclipse::filters dclipse_heap_allocs dclipse_options)

add_executable(consensus_benchmark consensus_benchmark.cc)
target_link_libraries(consensus_benchmark PRIVATE dclipse::consensus benchmark::benchmark
                                                  dclipse_options)

add_executable(experiment_benchmark experiment_benchmark.cc)
target_link_libraries(experiment_benchmark PRIVATE dclipse::experiments benchmark::benchmark
                                                   dclipse_options)
