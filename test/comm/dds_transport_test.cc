// DdsTransport on the loopback interface (CYCLONEDDS_URI=comm/loopback.xml,
// set by CTest): messages arrive as the bus delivers them, a team's protocol
// over DDS gives the bus's beliefs bit for bit, and a foreign sample on a
// topic is taken, counted and ignored.
#include "comm/dds_transport.h"

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "consensus/bus.h"
#include "consensus/comm_graph.h"
#include "consensus/protocol.h"
#include "consensus/strategy.h"
#include "datasets/sim2d.h"
#include "datasets/sim3d.h"
#include "dds/dds.h"
#include "experiments/distributed.h"
#include "experiments/simulated_trial.h"
#include "filters/preintegration.h"
#include "lie/same_state.h"
#include "wire_message.h"

namespace dclipse::comm {
namespace {

consensus::RmiMessage AnRmi() {
  consensus::RmiMessage message;
  message.sender = 1;
  message.time = 0.02;
  message.rmi = filters::UnicyclePreintegrator::Zero(0.0, 0.02, Eigen::Vector3d(1.0, 2.0, 3.0));
  return message;
}

consensus::SharedStateMessage AConsensusMessage() {
  consensus::SharedStateMessage message;
  message.sender = 1;
  message.partner = 2;
  message.time = 0.1;
  message.mean.Add<lie::SE2>({1, 0}, lie::SE2::Make(0.3, Eigen::Vector2d(1.0, -2.0)));
  message.mean.Add<lie::SE2>({2, 0}, lie::SE2::Make(-1.2, Eigen::Vector2d(0.5, 4.0)));
  message.covariance = Eigen::MatrixXd::Identity(6, 6);
  message.covariance(0, 4) = message.covariance(4, 0) = 0.25;
  return message;
}

TEST(DdsTransportTest, MessagesReachTheirReceiversAsTheBusDeliversThem) {
  DdsTransport dds({1, 2, 3});
  consensus::MessageBus bus;
  for (int repeat = 0; repeat < 3; ++repeat) {
    const consensus::Delivery<consensus::RmiMessage> rmi = dds.Send(AnRmi(), {2, 3});
    EXPECT_EQ(rmi.receivers, (std::vector<int>{2, 3}));
    EXPECT_EQ(consensus::Serialize(rmi.message),
              consensus::Serialize(bus.Send(AnRmi(), {2, 3}).message));
    // Robot 3 takes the sample it is not for, and drops it.
    const auto state = dds.Send(AConsensusMessage(), {2});
    EXPECT_EQ(state.receivers, (std::vector<int>{2}));
    EXPECT_EQ(consensus::Serialize(state.message), consensus::Serialize(AConsensusMessage()));
  }
  EXPECT_EQ(dds.foreign(), 0);
  EXPECT_EQ(dds.stats().lost, 0);
  EXPECT_EQ(dds.stats().messages, 6);
  EXPECT_EQ(
      dds.stats().bytes,
      bus.stats().bytes + 3 * static_cast<long>(consensus::Serialize(AConsensusMessage()).size()));
}

TEST(DdsTransportTest, BadNodesAreRefused) {
  EXPECT_THROW(DdsTransport({}), std::invalid_argument);
  EXPECT_THROW(DdsTransport({0, 1}), std::invalid_argument);
  EXPECT_THROW(DdsTransport({2, 2}), std::invalid_argument);
  DdsTransport dds({1, 2});
  consensus::RmiMessage from_robot_5 = AnRmi();
  from_robot_5.sender = 5;
  EXPECT_THROW(dds.Send(from_robot_5, {1}), std::invalid_argument);
  EXPECT_THROW(dds.Send(AnRmi(), {3}), std::invalid_argument);
  EXPECT_THROW(dds.Send(AnRmi(), {1}), std::invalid_argument);         // the sender
  EXPECT_THROW(dds.Send(AnRmi(), {2, 2}), std::invalid_argument);      // twice
  EXPECT_EQ(dds.Send(AnRmi(), {2}).receivers, (std::vector<int>{2}));  // still working
}

// Another publisher in the transport's partition writes a sample that is
// not the awaited one (robot 9's, with bytes that decode to nothing): the
// receiver takes and counts it, and gets the awaited message unchanged.
TEST(DdsTransportTest, AForeignSampleIsCountedAndIgnored) {
  DdsTransport dds({1, 2});
  const dds_entity_t participant = dds_create_participant(DDS_DOMAIN_DEFAULT, nullptr, nullptr);
  ASSERT_GT(participant, 0);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  dds_qos_t* partition = dds_create_qos();
  dds_qset_partition1(partition, dds.session().c_str());
  const dds_entity_t topic = dds_create_topic(participant, &dclipse_comm_WireMessage_desc,
                                              "dclipse_consensus", qos, nullptr);
  const dds_entity_t publisher = dds_create_publisher(participant, partition, nullptr);
  const dds_entity_t writer = dds_create_writer(publisher, topic, qos, nullptr);
  ASSERT_GT(writer, 0);
  dds_publication_matched_status_t status{};
  for (int wait = 0; wait < 2000 && status.current_count < 2; ++wait) {
    dds_get_publication_matched_status(writer, &status);
    dds_sleepfor(DDS_MSECS(1));
  }
  ASSERT_GE(status.current_count, 2u) << "the foreign writer found the nodes' readers";
  std::uint8_t junk[] = {0xde, 0xad, 0xbe, 0xef};
  dclipse_comm_WireMessage sample{};
  sample.sender = 9;
  sample.number = 1;
  sample.bytes._buffer = junk;
  sample.bytes._length = sample.bytes._maximum = 4;
  ASSERT_EQ(dds_write(writer, &sample), DDS_RETCODE_OK);
  const auto delivery = dds.Send(AConsensusMessage(), {2});
  EXPECT_EQ(delivery.receivers, (std::vector<int>{2}));
  EXPECT_EQ(consensus::Serialize(delivery.message), consensus::Serialize(AConsensusMessage()));
  EXPECT_GE(dds.foreign(), 1);  // robot 2's reader, and robot 1's if it took it first
  dds_delete_qos(qos);
  dds_delete_qos(partition);
  dds_delete(participant);
}

// A team's protocol, the same agents and strategy, once over the bus and
// once over DDS: every agent's belief at the end of 10 s is the same to the
// bit, on S1 (N = 3, 5) and on the 3D scenario (IMU robots), for both
// methods with passive listening.
struct TeamCase {
  std::string scenario;  // "S1" or "miluv_0b" (3D)
  int num_robots;
  bool proposed;
};

std::unique_ptr<experiments::Trial> MakeTrial(const TeamCase& team) {
  if (team.scenario == "S1") {
    datasets::Sim2dConfig config = datasets::Scenario("S1", team.num_robots);
    config.duration_s = 10.0;
    return std::make_unique<experiments::Sim2dTeamTrial>(datasets::Simulate(config, 5, 0));
  }
  datasets::Sim3dConfig config = datasets::Scenario3d(team.scenario);
  config.duration_s = 10.0;
  return std::make_unique<experiments::Sim3dTeamTrial>(datasets::Simulate(config, 5, 0));
}

std::vector<filters::Belief> RunTeam(const TeamCase& team, const experiments::Trial& trial,
                                     std::unique_ptr<consensus::Transport> transport,
                                     consensus::TransportStats* stats) {
  const consensus::CommGraph graph(trial.num_robots(), trial.edges());
  std::unique_ptr<consensus::ConsensusStrategy> strategy;
  if (team.proposed) {
    strategy = std::make_unique<consensus::ProposedConsensus>(graph, consensus::CiOptions{});
  } else {
    strategy = std::make_unique<consensus::SotaConsensus>();
  }
  consensus::Protocol protocol(graph, experiments::MakeAgents(trial, graph, {}),
                               std::move(strategy), std::move(transport));
  for (const experiments::TeamEvent& event : experiments::AllEvents(trial)) {
    experiments::Deliver(event, protocol);
  }
  *stats = protocol.transport().stats();
  std::vector<filters::Belief> beliefs;
  for (const consensus::Agent& agent : protocol.agents()) beliefs.push_back(agent.FullBelief());
  return beliefs;
}

class DdsProtocolTest : public ::testing::TestWithParam<TeamCase> {};

TEST_P(DdsProtocolTest, ATeamOverDdsHoldsTheBussBeliefsToTheBit) {
  const TeamCase team = GetParam();
  const std::unique_ptr<experiments::Trial> trial = MakeTrial(team);
  std::vector<int> robots;
  for (int r = 1; r <= trial->num_robots(); ++r) robots.push_back(r);
  consensus::TransportStats bus_stats, dds_stats;
  const auto over_bus =
      RunTeam(team, *trial, std::make_unique<consensus::MessageBus>(), &bus_stats);
  const auto over_dds = RunTeam(team, *trial, std::make_unique<DdsTransport>(robots), &dds_stats);
  EXPECT_GT(bus_stats.state_bytes, 0) << "no exchange took place";
  ASSERT_EQ(over_bus.size(), over_dds.size());
  for (size_t k = 0; k < over_bus.size(); ++k) {
    EXPECT_TRUE(lie::SameState(over_dds[k].mean, over_bus[k].mean)) << "robot " << k + 1;
    EXPECT_TRUE(over_dds[k].covariance == over_bus[k].covariance) << "robot " << k + 1;
  }
  EXPECT_EQ(dds_stats.messages, bus_stats.messages);
  EXPECT_EQ(dds_stats.bytes, bus_stats.bytes);
  EXPECT_EQ(dds_stats.lost, 0);
}

INSTANTIATE_TEST_SUITE_P(Teams, DdsProtocolTest,
                         ::testing::Values(TeamCase{"S1", 3, true}, TeamCase{"S1", 3, false},
                                           TeamCase{"S1", 5, true}, TeamCase{"S1", 5, false},
                                           TeamCase{"miluv_0b", 3, true},
                                           TeamCase{"miluv_0b", 3, false}),
                         [](const ::testing::TestParamInfo<TeamCase>& case_info) {
                           return (case_info.param.scenario == "S1"
                                       ? "S1_N" + std::to_string(case_info.param.num_robots)
                                       : std::string("Sim3d")) +
                                  (case_info.param.proposed ? "_proposed" : "_sota");
                         });

}  // namespace
}  // namespace dclipse::comm
