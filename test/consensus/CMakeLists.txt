dclipse_add_test(consensus_test
  SOURCES ci_test.cc comm_graph_test.cc recondition_test.cc fusion_test.cc lossy_transport_test.cc messages_test.cc
          robot_model_test.cc window_estimator_test.cc
  LIBS dclipse::consensus)
# Agents and the protocol on the 2D simulator's data (experiments/distributed.h
# maps its events onto the protocol).
dclipse_add_test(protocol_test
  SOURCES agent_test.cc protocol_test.cc robot_protocol_test.cc
  LIBS dclipse::experiments)
