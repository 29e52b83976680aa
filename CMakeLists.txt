cmake_minimum_required(VERSION 3.22)
project(dclipse VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DCLIPSE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DCLIPSE_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
option(DCLIPSE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
set(DCLIPSE_MARCH "x86-64" CACHE STRING
    "Instruction set, passed to -march (x86-64: every x86-64 CPU; x86-64-v3, native, ...)")
option(DCLIPSE_WERROR "Treat warnings as errors (the ci presets)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(DclipseDependencies)
include(DclipseCompileOptions)

add_subdirectory(lie)
add_subdirectory(factors)
add_subdirectory(filters)
add_subdirectory(datasets)
add_subdirectory(consensus)
add_subdirectory(comm)
add_subdirectory(experiments)

if(DCLIPSE_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
  add_subdirectory(test)
endif()

if(DCLIPSE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
