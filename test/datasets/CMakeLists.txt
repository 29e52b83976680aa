dclipse_add_test(datasets_test SOURCES miluv_test.cc sim2d_test.cc sim3d_test.cc
                 sim3d_consistency_test.cc LIBS dclipse::datasets dclipse::factors)

# The 3D data's EKF consistency on the Gaussian core at 500 trials (its
# default-run version has 50): about 40 s, so not in the default run
# (`ctest --preset montecarlo`).
add_executable(sim3d_consistency_montecarlo_test sim3d_consistency_test.cc)
target_link_libraries(sim3d_consistency_montecarlo_test PRIVATE dclipse::datasets GTest::gtest
                                                                GTest::gtest_main dclipse_options)
target_compile_definitions(sim3d_consistency_montecarlo_test PRIVATE DCLIPSE_SIM3D_EKF_TRIALS=500)
gtest_discover_tests(sim3d_consistency_montecarlo_test TEST_PREFIX "montecarlo."
                     TEST_FILTER "Sim3dConsistencyTest.SingleRobotEkfIsConsistentOnTheGaussianCore"
                     PROPERTIES LABELS montecarlo TIMEOUT 3600 DISCOVERY_TIMEOUT 60)
