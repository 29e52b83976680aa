# dclipse_add_test(<name> SOURCES <files> [LIBS <libs>] [LABELS <labels>]
#                  [ENVIRONMENT <VAR=value>...])
# One GoogleTest binary; its tests are registered with CTest one by one.
function(dclipse_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS;ENVIRONMENT" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main
                                        dclipse_options)
  target_compile_definitions(${name} PRIVATE
                             DCLIPSE_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  set(labels unit)
  if(ARG_LABELS)
    set(labels ${ARG_LABELS})
  endif()
  set(properties LABELS "${labels}")
  if(ARG_ENVIRONMENT)
    list(APPEND properties ENVIRONMENT "${ARG_ENVIRONMENT}")
  endif()
  gtest_discover_tests(${name} PROPERTIES ${properties} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(lie)
add_subdirectory(factors)
add_subdirectory(filters)
add_subdirectory(datasets)
add_subdirectory(consensus)
add_subdirectory(comm)
add_subdirectory(experiments)
