dclipse_add_test(consensus_test
  SOURCES ci_test.cc recondition_test.cc fusion_test.cc messages_test.cc agent_test.cc
  LIBS dclipse::consensus)
