add_library(dclipse_experiments
  metrics.cc
  estimator.cc
  trial.cc
  simulated_trial.cc
  miluv_trial.cc
  estimators.cc
  centralized.cc
  distributed.cc
  monte_carlo.cc
  study.cc
  trial_result.cc
  robot_stream.cc
  robot_process.cc
  results.cc)
add_library(dclipse::experiments ALIAS dclipse_experiments)
target_include_directories(dclipse_experiments PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dclipse_experiments
  PUBLIC Eigen3::Eigen dclipse::comm dclipse::consensus dclipse::datasets dclipse::filters
         Threads::Threads dclipse_options
  PRIVATE nlohmann_json::nlohmann_json)

# What the experiment binaries share (flags, estimators by name, the report,
# their studies over the ranks of an MPI job). MPI's C API, without Open
# MPI's deprecated C++ bindings, which mpi.h would otherwise pull in.
add_library(dclipse_experiments_cli cli.cc sim2d_flags.cc mpi_trials.cc)
target_link_libraries(dclipse_experiments_cli PUBLIC dclipse::experiments gflags glog::glog
                                              dclipse_options PRIVATE MPI::MPI_C)
target_compile_definitions(dclipse_experiments_cli PRIVATE
  DCLIPSE_PYTHON="${DCLIPSE_PYTHON}"
  DCLIPSE_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plots/plot_results.py"
  OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)

add_executable(dclipse_sim dclipse_sim.cc)
target_link_libraries(dclipse_sim PRIVATE dclipse_experiments_cli dclipse_options)

add_executable(dclipse_robot dclipse_robot.cc)
target_link_libraries(dclipse_robot PRIVATE dclipse_experiments_cli dclipse_options)

add_executable(dclipse_miluv dclipse_miluv.cc)
target_link_libraries(dclipse_miluv PRIVATE dclipse_experiments_cli dclipse_options)
