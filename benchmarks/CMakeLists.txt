# The heap-allocation counter (heap_allocs.h), linked as objects so that its
# malloc interposes glibc's in every binary that links it.
add_library(dclipse_heap_allocs OBJECT heap_allocs.cc)
target_include_directories(dclipse_heap_allocs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dclipse_heap_allocs PUBLIC benchmark::benchmark PRIVATE dclipse_options)

# One translation unit per group (see lie_benchmark.h), as objects shared by
# lie_benchmark and lie_manif_benchmark.
add_library(dclipse_lie_benchmarks OBJECT lie_benchmark_se2.cc lie_benchmark_se3.cc
                                          lie_benchmark_se23.cc)
target_link_libraries(dclipse_lie_benchmarks PUBLIC dclipse::lie benchmark::benchmark
                                             PRIVATE dclipse_options)
add_executable(lie_benchmark lie_benchmark.cc)
target_link_libraries(lie_benchmark PRIVATE dclipse_lie_benchmarks dclipse_heap_allocs
                                            dclipse_options)

# lie_benchmark with manif's SE2d timed beside dclipse's SE2 on the same inputs
# (lie_manif_se2_benchmark.cc, the only unit that sees manif's headers), for
# comparison only: manif is not a dependency, and this target exists only
# when its headers are given, e.g. -DDCLIPSE_MANIF_INCLUDE_DIR=/tmp/manif/include
# (tl::optional is taken from manif's external/ folder unless found elsewhere).
set(DCLIPSE_MANIF_INCLUDE_DIR "" CACHE PATH
    "manif's include folder, to build lie_manif_benchmark (empty: not built)")
if(DCLIPSE_MANIF_INCLUDE_DIR)
  if(NOT EXISTS "${DCLIPSE_MANIF_INCLUDE_DIR}/manif/SE2.h")
    message(FATAL_ERROR "DCLIPSE_MANIF_INCLUDE_DIR: no manif/SE2.h in ${DCLIPSE_MANIF_INCLUDE_DIR}")
  endif()
  find_path(DCLIPSE_TL_OPTIONAL_INCLUDE_DIR tl/optional.hpp
            PATHS "${DCLIPSE_MANIF_INCLUDE_DIR}/../external/tl" REQUIRED)
  add_executable(lie_manif_benchmark lie_benchmark.cc lie_manif_se2_benchmark.cc)
  target_include_directories(lie_manif_benchmark SYSTEM PRIVATE "${DCLIPSE_MANIF_INCLUDE_DIR}"
                                                                "${DCLIPSE_TL_OPTIONAL_INCLUDE_DIR}")
  target_link_libraries(lie_manif_benchmark PRIVATE dclipse_lie_benchmarks dclipse_heap_allocs
                                                    dclipse_options)
endif()

add_executable(ekf_benchmark ekf_benchmark.cc)
target_link_libraries(ekf_benchmark PRIVATE dclipse::filters dclipse_heap_allocs dclipse_options)

add_executable(consensus_benchmark consensus_benchmark.cc)
target_link_libraries(consensus_benchmark PRIVATE dclipse::consensus benchmark::benchmark
                                                  dclipse_options)

add_executable(comm_benchmark comm_benchmark.cc)
target_link_libraries(comm_benchmark PRIVATE dclipse::comm benchmark::benchmark dclipse_options)
target_compile_definitions(comm_benchmark PRIVATE
                           DCLIPSE_DDS_LOOPBACK_URI="${DCLIPSE_DDS_LOOPBACK_URI}")

# The round trip of a shared-state message between two processes over DDS
# (comm_roundtrip.cc), and a short run of it as a test when tests are built.
add_executable(comm_roundtrip comm_roundtrip.cc)
target_link_libraries(comm_roundtrip PRIVATE dclipse::comm dclipse_options)
target_compile_definitions(comm_roundtrip PRIVATE
                           DCLIPSE_DDS_LOOPBACK_URI="${DCLIPSE_DDS_LOOPBACK_URI}")
if(DCLIPSE_BUILD_TESTS)
  add_test(NAME comm_roundtrip_test COMMAND comm_roundtrip --round_trips=50 --warmup=5)
  set_tests_properties(comm_roundtrip_test PROPERTIES LABELS unit TIMEOUT 120
                       ENVIRONMENT "CYCLONEDDS_URI=${DCLIPSE_DDS_LOOPBACK_URI}")
endif()

add_executable(experiment_benchmark experiment_benchmark.cc)
target_link_libraries(experiment_benchmark PRIVATE dclipse::experiments benchmark::benchmark
                                                   dclipse_options)
