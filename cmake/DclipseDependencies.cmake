# Every dependency comes from Debian's packages (scripts/install_deps.sh);
# nothing is downloaded at configure or build time.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)
if(DCLIPSE_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(DCLIPSE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
