# The network transports (ARCHITECTURE.md, `comm/`): Eclipse Cyclone DDS
# behind consensus::Transport.
enable_language(C)

# The message type, compiled by Cyclone's idlc into C (wire_message.h/.c in
# this binary folder). The generated C is third-party code: it is compiled in
# an object library of its own, with the instruction set but not the
# project's C++ warnings.
idlc_generate(TARGET dclipse_comm_idl FILES wire_message.idl)
add_library(dclipse_comm_messages OBJECT)
target_link_libraries(dclipse_comm_messages PRIVATE dclipse_comm_idl CycloneDDS::ddsc)
target_compile_options(dclipse_comm_messages PRIVATE -march=${DCLIPSE_MARCH})
set_target_properties(dclipse_comm_messages PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(dclipse_comm dds_node.cc dds_transport.cc lockstep.cc real_time.cc
                         $<TARGET_OBJECTS:dclipse_comm_messages>)
add_library(dclipse::comm ALIAS dclipse_comm)
target_include_directories(dclipse_comm PUBLIC ${PROJECT_SOURCE_DIR}
                                        PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(dclipse_comm PUBLIC dclipse::consensus PRIVATE CycloneDDS::ddsc
                                                                     dclipse_options)

# The loopback-only configuration every test selects (CYCLONEDDS_URI).
set(DCLIPSE_DDS_LOOPBACK_URI "file://${CMAKE_CURRENT_SOURCE_DIR}/loopback.xml"
    CACHE INTERNAL "Cyclone DDS configuration of the tests")
