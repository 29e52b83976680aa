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
find_package(nlohmann_json 3 REQUIRED)
# filters/normal_equations: SuiteSparse's AMD ordering (libsuitesparse-dev,
# which Ceres' sparse Cholesky uses too).
find_path(DCLIPSE_AMD_INCLUDE_DIR amd.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(DCLIPSE_AMD_LIBRARY amd REQUIRED)
add_library(dclipse_suitesparse_amd INTERFACE)
target_include_directories(dclipse_suitesparse_amd SYSTEM INTERFACE ${DCLIPSE_AMD_INCLUDE_DIR})
target_link_libraries(dclipse_suitesparse_amd INTERFACE ${DCLIPSE_AMD_LIBRARY})
# comm/: Eclipse Cyclone DDS's C API and its IDL compiler, idlc.
find_package(CycloneDDS 0.10 REQUIRED)
# Studies over several processes (experiments/mpi_trials.h): Open MPI's C API.
# FindMPI checks it with the C compiler (gcc, which g++ depends on).
enable_language(C)
find_package(MPI REQUIRED COMPONENTS C)

# The figures need Debian's python3 with python3-matplotlib; /usr/bin comes
# first so that a python3 of another installation (pyenv, conda) earlier on
# PATH, without matplotlib, is not picked.
find_program(DCLIPSE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT DCLIPSE_PYTHON)
  find_program(DCLIPSE_PYTHON NAMES python3 REQUIRED)
endif()
execute_process(COMMAND ${DCLIPSE_PYTHON} -c "import matplotlib"
                RESULT_VARIABLE DCLIPSE_MATPLOTLIB_MISSING OUTPUT_QUIET ERROR_QUIET)
if(DCLIPSE_MATPLOTLIB_MISSING)
  message(FATAL_ERROR "${DCLIPSE_PYTHON} cannot import matplotlib: install python3-matplotlib "
                      "(scripts/install_deps.sh), or set DCLIPSE_PYTHON to a python3 that has it")
endif()
