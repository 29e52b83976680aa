# The DDS transport, on the loopback interface only (comm/loopback.xml).
dclipse_add_test(comm_test SOURCES dds_transport_test.cc lockstep_test.cc
                 LIBS dclipse::comm dclipse::experiments
                 ENVIRONMENT "CYCLONEDDS_URI=${DCLIPSE_DDS_LOOPBACK_URI}")
# The sample type, for the test that publishes a foreign sample.
target_include_directories(comm_test PRIVATE ${PROJECT_BINARY_DIR}/comm)
target_link_libraries(comm_test PRIVATE CycloneDDS::ddsc)
