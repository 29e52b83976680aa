// One robot's side of the protocol (consensus/robot_protocol.h) on a line
// graph 1 - 2 - 3 - 4: whom its RMIs and consensus messages are for, the
// round clock, and bad arguments. The team's Protocol runs these rules
// (protocol_test) and so do robot processes (robot_process_test).
#include "consensus/robot_protocol.h"

#include <memory>
#include <stdexcept>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "consensus/ci.h"
#include "consensus/strategy.h"
#include "datasets/sim2d.h"
#include "experiments/distributed.h"
#include "experiments/simulated_trial.h"
#include "factors/inter_robot_range.h"
#include "lie/composite.h"

namespace dclipse::consensus {
namespace {

const CommGraph kLine(4, {{1, 2}, {2, 3}, {3, 4}});

std::shared_ptr<const ConsensusStrategy> Strategy() { return std::make_shared<SotaConsensus>(); }

// A message over the given robots' pose blocks.
SharedStateMessage MessageOver(int sender, int partner, const std::vector<int>& robots) {
  SharedStateMessage message;
  message.sender = sender;
  message.partner = partner;
  for (int r : robots) message.mean.Add<lie::SE2>({r, 0, 0}, lie::SE2::Element::Identity());
  message.covariance = Eigen::MatrixXd::Identity(message.mean.Dim(), message.mean.Dim());
  return message;
}

TEST(RobotProtocolTest, AnRmiIsForEveryOtherRobotThatHoldsItsSender) {
  EXPECT_EQ(RobotProtocol(1, kLine, Strategy()).RmiReceivers(), (std::vector<int>{2}));
  EXPECT_EQ(RobotProtocol(2, kLine, Strategy()).RmiReceivers(), (std::vector<int>{1, 3}));
  EXPECT_EQ(RobotProtocol(4, kLine, Strategy()).RmiReceivers(), (std::vector<int>{3}));
}

TEST(RobotProtocolTest, AConsensusMessageIsForThePartnerAndTheListenersHoldingPartOfIt) {
  const RobotProtocol robot(2, kLine, Strategy());
  // X_2 ∩ X_3 = {2, 3}: robot 1 holds 2, robot 4 holds 3.
  EXPECT_EQ(robot.ConsensusReceivers(MessageOver(2, 3, {2, 3}), 3), (std::vector<int>{3, 1, 4}));
  // Over robot 1 only: robot 4 holds none of it.
  EXPECT_EQ(robot.ConsensusReceivers(MessageOver(2, 3, {1}), 3), (std::vector<int>{3, 1}));
  ProtocolOptions no_passive;
  no_passive.passive_listening = false;
  const RobotProtocol deaf(2, kLine, Strategy(), no_passive);
  EXPECT_EQ(deaf.ConsensusReceivers(MessageOver(2, 3, {2, 3}), 3), (std::vector<int>{3}));
}

// S1 with three robots, 1 s: its agents and events.
struct S1 {
  S1() : config(datasets::Scenario("S1", 3)) {
    config.duration_s = 1.0;
    trial = std::make_unique<experiments::Sim2dTeamTrial>(datasets::Simulate(config, 3, 0));
    graph = std::make_unique<CommGraph>(3, trial->edges());
    agents = experiments::MakeAgents(*trial, *graph, {});
  }
  datasets::Sim2dConfig config;
  std::unique_ptr<experiments::Sim2dTeamTrial> trial;
  std::unique_ptr<CommGraph> graph;
  std::vector<Agent> agents;
};

TEST(RobotProtocolTest, OneRmiRoundPerInstant) {
  S1 s1;
  RobotProtocol robot(1, *s1.graph, Strategy());
  EXPECT_TRUE(robot.RmiRoundDue(0.0));  // no round yet
  robot.StartRmiRound(s1.agents[0], 0.5);
  EXPECT_FALSE(robot.RmiRoundDue(0.5));
  EXPECT_FALSE(robot.RmiRoundDue(0.5 + 0.1 * kSameInstant));  // k / rate rounding
  EXPECT_TRUE(robot.RmiRoundDue(0.52));
  EXPECT_TRUE(robot.RmiRoundDue(0.48));
}

TEST(RobotProtocolTest, InterRobotMeasurementsNameAnotherRobotsBlock) {
  S1 s1;
  int inter_robot = 0, own = 0;
  s1.trial->ForEachEvent([&](const experiments::TeamEvent& event) {
    const auto* measurement = std::get_if<experiments::RobotMeasurement>(&event.data);
    if (measurement == nullptr) return;
    const bool range = measurement->factor->type() == factors::InterRobotRange<lie::SE2>::kType;
    for (int observer : measurement->observers) {
      EXPECT_EQ(RobotProtocol::IsInterRobot(observer, *measurement->factor), range);
      ++(range ? inter_robot : own);
    }
  });
  EXPECT_GT(inter_robot, 0);
  EXPECT_GT(own, 0);
}

TEST(RobotProtocolTest, APartnerConcludesAnExchangeOnlyWithItsOwnMessage) {
  S1 s1;
  const Edge edge = s1.graph->EdgeOfSlot(0);
  const RobotProtocol robot(edge.first, *s1.graph, Strategy());
  Agent& agent = s1.agents[edge.first - 1];
  const SharedStateMessage own = robot.Outgoing(agent, edge.second, 0.0);
  EXPECT_THROW(robot.OnExchange(agent, edge, nullptr, &own, 0.0), std::invalid_argument);
  // Its own message without the partner's: no fusion, the belief unchanged.
  const filters::Belief before = agent.FullBelief();
  robot.OnExchange(agent, edge, &own, nullptr, 0.0);
  EXPECT_EQ(agent.FullBelief().covariance, before.covariance);
}

TEST(RobotProtocolTest, BadArgumentsAreErrors) {
  EXPECT_THROW(RobotProtocol(0, kLine, Strategy()), std::invalid_argument);
  EXPECT_THROW(RobotProtocol(5, kLine, Strategy()), std::invalid_argument);
  EXPECT_THROW(RobotProtocol(1, kLine, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace dclipse::consensus
