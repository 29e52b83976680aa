dclipse_add_test(experiments_test SOURCES metrics_test.cc study_test.cc distributed_test.cc
                                          trial_result_test.cc mpi_study_test.cc
                 LIBS dclipse::experiments dclipse_experiments_cli nlohmann_json::nlohmann_json)
# Per-robot event streams: the format, the union of a trial's streams, the
# distributed estimators on them, every bad input.
dclipse_add_test(robot_stream_test SOURCES robot_stream_test.cc LIBS dclipse::experiments)

# The claims tests read the profiles as dclipse_sim --flagfile does.
set(DCLIPSE_PROFILES_DIR "${PROJECT_SOURCE_DIR}/experiments/profiles")
target_compile_definitions(experiments_test PRIVATE
                           DCLIPSE_PROFILES_DIR="${DCLIPSE_PROFILES_DIR}")

# The figure script on synthetic result files, with the configured python3.
add_test(NAME plot_results_test
         COMMAND ${DCLIPSE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/plot_results_test.py)
set_tests_properties(plot_results_test PROPERTIES LABELS unit)

# dclipse_sim's command line: bad flag values, --flagfile, a small run with
# figures.
add_test(NAME dclipse_sim_cli_test
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/dclipse_sim_cli_test.sh $<TARGET_FILE:dclipse_sim>)
set_tests_properties(dclipse_sim_cli_test PROPERTIES LABELS unit)

# The passive-listening table from synthetic summaries.
add_test(NAME table_passive_test
         COMMAND ${DCLIPSE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/table_passive_test.py)
set_tests_properties(table_passive_test PROPERTIES LABELS unit)
add_test(NAME table_study_test
         COMMAND ${DCLIPSE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/table_study_test.py)
set_tests_properties(table_study_test PROPERTIES LABELS unit)

# The paper's claims at its trial count (200 trials of 30 s; S1 with N = 3, 5,
# 9, 17), with the default sensors and with the paper profile: about 35
# minutes per profile on 2 cores, so not in the default run
# (`ctest --preset release -L montecarlo`).
dclipse_add_test(paper_claims_test SOURCES distributed_test.cc
                 LIBS dclipse::experiments dclipse_experiments_cli
                 DEFINITIONS DCLIPSE_PROFILES_DIR="${DCLIPSE_PROFILES_DIR}"
                             DCLIPSE_CLAIMS_TRIALS=200 DCLIPSE_CLAIMS_DURATION_S=30.0
                             DCLIPSE_PASSIVE_TRIALS=200 DCLIPSE_PASSIVE_DURATION_S=30.0
                             "DCLIPSE_PASSIVE_TEAM_SIZES=3,5,9,17"
                 LABELS montecarlo PREFIX "paper_claims." TIMEOUT 7200)

# The paper's experiment on the 3D simulator: 100 trials of 10 s in the
# default run, 200 trials of 30 s with the label montecarlo.
dclipse_add_test(experiment3d_test SOURCES experiment3d_test.cc LIBS dclipse::experiments)
dclipse_add_test(experiment3d_montecarlo_test SOURCES experiment3d_test.cc
                 LIBS dclipse::experiments
                 DEFINITIONS DCLIPSE_3D_TRIALS=200 DCLIPSE_3D_BATCH_TRIALS=100
                             DCLIPSE_3D_DURATION_S=30.0
                 LABELS montecarlo PREFIX "montecarlo." TIMEOUT 7200)

# The batch's initializer only moves its solve's start.
dclipse_add_test(centralized_batch_test SOURCES centralized_batch_test.cc
                 LIBS dclipse::experiments)

# The centralized EKF's joint update against the sequential one: S1 with
# N = 9 in the default run, N = 33 (50 trials of 30 s) with the label
# montecarlo.
dclipse_add_test(centralized_joint_test SOURCES centralized_joint_test.cc
                 LIBS dclipse::experiments)
dclipse_add_test(centralized_joint_montecarlo_test SOURCES centralized_joint_test.cc
                 LIBS dclipse::experiments
                 DEFINITIONS DCLIPSE_JOINT_ROBOTS=33 DCLIPSE_JOINT_TRIALS=50
                             DCLIPSE_JOINT_DURATION_S=30.0
                 LABELS montecarlo PREFIX "montecarlo." TIMEOUT 3600)

# The sliding-window agent: its equivalences and, on reduced trial counts,
# its consistency; 100 trials of 30 s (S1, N = 3 and 9; the 3D scenario)
# with the label montecarlo.
dclipse_add_test(window_test SOURCES window_test.cc LIBS dclipse::experiments)
dclipse_add_test(window_montecarlo_test SOURCES window_test.cc
                 LIBS dclipse::experiments
                 DEFINITIONS DCLIPSE_WINDOW_TRIALS=100 DCLIPSE_WINDOW_DURATION_S=30.0
                             "DCLIPSE_WINDOW_TEAM_SIZES=3,9" DCLIPSE_WINDOW_3D_TRIALS=100
                             DCLIPSE_WINDOW_3D_DURATION_S=30.0
                 LABELS montecarlo PREFIX "montecarlo." TIMEOUT 7200)

# MILUV experiments as trials, and dclipse_miluv's command line.
dclipse_add_test(miluv_trial_test SOURCES miluv_trial_test.cc LIBS dclipse::experiments)
add_test(NAME dclipse_miluv_cli_test
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/dclipse_miluv_cli_test.sh
                 $<TARGET_FILE:dclipse_miluv>)
set_tests_properties(dclipse_miluv_cli_test PROPERTIES LABELS unit)

# dclipse_sim and dclipse_miluv under `mpirun -n 2`: the same results as one
# process, and a failure on any rank ends the job.
add_test(NAME mpi_study_test
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/mpi_study_test.sh ${MPIEXEC_EXECUTABLE}
                 ${DCLIPSE_PYTHON} $<TARGET_FILE:dclipse_sim> $<TARGET_FILE:dclipse_miluv>)
set_tests_properties(mpi_study_test PROPERTIES LABELS unit TIMEOUT 600
                     ENVIRONMENT "CYCLONEDDS_URI=${DCLIPSE_DDS_LOOPBACK_URI}")

# The Table I fit's search and report with a stand-in for dclipse_sim.
add_test(NAME fit_paper_profile_test
         COMMAND ${DCLIPSE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/fit_paper_profile_test.py)
set_tests_properties(fit_paper_profile_test PROPERTIES LABELS unit)

# dclipse_robot in lockstep and in real time: robot processes over DDS on the
# loopback interface, started by scripts/run_robots.sh, against the
# in-process run; with faults.
dclipse_add_test(robot_process_test SOURCES robot_process_test.cc
                 LIBS dclipse::experiments dclipse_experiments_cli dclipse::comm
                      nlohmann_json::nlohmann_json
                 ENVIRONMENT "CYCLONEDDS_URI=${DCLIPSE_DDS_LOOPBACK_URI}")
target_compile_definitions(robot_process_test PRIVATE
  DCLIPSE_LAUNCHER="${PROJECT_SOURCE_DIR}/scripts/run_robots.sh"
  DCLIPSE_BUILD_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(robot_process_test dclipse_robot dclipse_sim)

# Two robots in network namespaces of their own over a veth pair (issue 15,
# optional): skipped, saying why, where the machine allows no namespaces.
add_test(NAME robot_netns_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_netns_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(robot_netns_test PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 300
                     ENVIRONMENT "PYTHON=${DCLIPSE_PYTHON}")
