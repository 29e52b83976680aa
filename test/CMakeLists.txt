# dclipse_add_test(<name> SOURCES <files> [LIBS <libs>] [DEFINITIONS <defs>]
#                  [LABELS <labels>] [PREFIX <prefix>] [TIMEOUT <s>]
#                  [ENVIRONMENT <VAR=value>...])
# One GoogleTest binary; its tests are registered with CTest one by one, their
# names after PREFIX (a binary of the label montecarlo that builds the same
# sources as a default one, with its own definitions, takes "montecarlo.").
function(dclipse_add_test name)
  cmake_parse_arguments(ARG "" "PREFIX;TIMEOUT" "SOURCES;LIBS;DEFINITIONS;LABELS;ENVIRONMENT"
                        ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main
                                        dclipse_options)
  target_compile_definitions(${name} PRIVATE
                             DCLIPSE_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared" ${ARG_DEFINITIONS})
  set(labels unit)
  if(ARG_LABELS)
    set(labels ${ARG_LABELS})
  endif()
  set(properties LABELS "${labels}")
  if(ARG_TIMEOUT)
    list(APPEND properties TIMEOUT ${ARG_TIMEOUT})
  endif()
  if(ARG_ENVIRONMENT)
    list(APPEND properties ENVIRONMENT "${ARG_ENVIRONMENT}")
  endif()
  gtest_discover_tests(${name} TEST_PREFIX "${ARG_PREFIX}" PROPERTIES ${properties}
                       DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(lie)
add_subdirectory(factors)
add_subdirectory(filters)
add_subdirectory(datasets)
add_subdirectory(consensus)
add_subdirectory(comm)
add_subdirectory(experiments)
