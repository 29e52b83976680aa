add_library(dclipse_consensus
  agent.cc
  ci.cc
  comm_graph.cc
  fusion.cc
  lossy_transport.cc
  messages.cc
  protocol.cc
  robot_protocol.cc
  recondition.cc
  robot_model.cc
  shared_state.cc
  state_estimator.cc
  strategy.cc
  window_estimator.cc)
add_library(dclipse::consensus ALIAS dclipse_consensus)
target_include_directories(dclipse_consensus PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dclipse_consensus PUBLIC dclipse::filters glog::glog
                                               dclipse_options)
