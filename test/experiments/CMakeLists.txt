dclipse_add_test(experiments_test SOURCES metrics_test.cc study_test.cc distributed_test.cc
                 LIBS dclipse::experiments nlohmann_json::nlohmann_json)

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
