add_library(dclipse_consensus
  agent.cc
  ci.cc
  fusion.cc
  messages.cc
  recondition.cc
  shared_state.cc
  strategy.cc)
add_library(dclipse::consensus ALIAS dclipse_consensus)
target_include_directories(dclipse_consensus PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dclipse_consensus PUBLIC dclipse::datasets dclipse::filters glog::glog
                                               dclipse_options)
