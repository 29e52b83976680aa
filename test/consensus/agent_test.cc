// Agents and the consensus strategies: agreement after a direct exchange,
// passive listening, the SoTA's full-state inflation, and bad messages.
// (The protocol's rules are in protocol_test.cc.)
#include "consensus/agent.h"

#include <cmath>
#include <variant>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "consensus/bus.h"
#include "consensus/comm_graph.h"
#include "consensus/protocol.h"
#include "consensus/shared_state.h"
#include "consensus/strategy.h"
#include "datasets/sim2d.h"
#include "experiments/distributed.h"
#include "experiments/simulated_trial.h"
#include "filters/preintegration.h"

namespace dclipse::consensus {
namespace {

// The planar RMI of a message (the tests' messages are planar).
factors::Se2Rmi& Planar(RmiMessage& message) { return std::get<factors::Se2Rmi>(message.rmi); }

// S1 with three robots; agents that ran the protocol over the first second
// of a trial without its exchanges, so that their beliefs differ (robot 1
// has GPS and ranges with both, robots 2 and 3 only with robot 1).
class AgentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = datasets::Scenario("S1", 3);
    config_.duration_s = 1.0;
    const experiments::Sim2dTeamTrial trial(datasets::Simulate(config_, 5, 0));
    AgentOptions options;
    options.ekf.gate_probability["prior"] = 1.0;
    Protocol protocol(graph_, experiments::MakeAgents(trial, graph_, options),
                      std::make_unique<ProposedConsensus>(graph_, CiOptions{}),
                      std::make_unique<MessageBus>());
    trial.ForEachEvent([&](const experiments::TeamEvent& event) {
      if (!std::holds_alternative<experiments::ExchangeSlot>(event.data)) {
        experiments::Deliver(event, protocol);
      }
      t_ = event.time;
    });
    agents_ = std::move(protocol).ReleaseAgents();
  }

  // Both messages of exchange (1, 2) at t_, each carrying `belief`.
  std::vector<SharedStateMessage> ExchangeOf(const filters::Belief& belief) const {
    std::vector<SharedStateMessage> heard(2);
    for (int k = 0; k < 2; ++k) {
      heard[k].sender = k + 1;
      heard[k].partner = 2 - k;
      heard[k].time = t_;
      heard[k].mean = belief.mean;
      heard[k].covariance = belief.covariance;
    }
    return heard;
  }

  static void ExpectSameBelief(const filters::Belief& a, const filters::Belief& b, double tol) {
    EXPECT_LE(a.mean.Minus(b.mean).norm(), tol);
    EXPECT_LE((a.covariance - b.covariance).cwiseAbs().maxCoeff(), tol);
  }

  datasets::Sim2dConfig config_;
  CommGraph graph_ = CommGraph::Star(3);
  std::vector<Agent> agents_;
  MessageBus bus_;
  double t_ = 0.0;
};

TEST_F(AgentTest, AfterADirectExchangeBothRobotsHoldTheSameSharedBelief) {
  const ProposedConsensus proposed(graph_, CiOptions{});
  Agent& a = agents_[0];
  Agent& b = agents_[1];
  ASSERT_GT(a.Marginal({1, 2}).mean.Minus(b.Marginal({1, 2}).mean).norm(), 1e-6)
      << "the beliefs should differ before the exchange";
  const SharedStateMessage sent_a = proposed.Outgoing(a, 2, t_);
  const SharedStateMessage sent_b = proposed.Outgoing(b, 1, t_);
  EXPECT_EQ(sent_a.mean.NumBlocks(), 2);  // the shared state (1, 2), not robot 1's full state
  proposed.Direct(a, sent_a, bus_.Send(sent_b, {a.id()}).message);
  proposed.Direct(b, sent_b, bus_.Send(sent_a, {b.id()}).message);
  ExpectSameBelief(a.Marginal({1, 2}), b.Marginal({1, 2}), 1e-9);
  // The consensus is the pair consensus a listener computes from the two
  // messages.
  ExpectSameBelief(a.Marginal({1, 2}), proposed.PairConsensus(sent_a, sent_b), 1e-9);
}

TEST_F(AgentTest, APassiveListenerFusesTheOverlapOfAnOverheardExchange) {
  const ProposedConsensus proposed(graph_, CiOptions{});
  Agent& listener = agents_[2];  // robot 3 holds 1 and 3; the exchange is (1, 2)
  const filters::Belief before = listener.Marginal({1});
  const SharedStateMessage m1 = proposed.Outgoing(agents_[0], 2, t_);
  const SharedStateMessage m2 = proposed.Outgoing(agents_[1], 1, t_);
  const filters::Belief consensus = proposed.PairConsensus(m1, m2);
  listener.CatchUp(t_);
  proposed.Passive(listener, {m1, m2});
  const filters::Belief after = listener.Marginal({1});
  // Robot 3's belief of robot 1 moves towards the pair's and tightens.
  EXPECT_LT(after.covariance.trace(), before.covariance.trace());
  const lie::CompositeState pair_1 = consensus.mean.Subset({{1, 0}});
  EXPECT_LT(after.mean.Minus(pair_1).norm(), before.mean.Minus(pair_1).norm());
  EXPECT_EQ(listener.rejected().size(), 0u);
}

// The other readings of passive consensus (strategy.h, PassiveFusion), on
// robot 3 overhearing (1, 2): its overlap is robot 1's block.
TEST_F(AgentTest, APassiveListenerThatAdoptsTakesThePairsConsensusOfTheOverlap) {
  const ProposedConsensus pair_method(graph_, CiOptions{});
  const ProposedConsensus adopting(graph_, CiOptions{}, {PassiveFusion::kAdopt, std::nullopt});
  Agent& listener = agents_[2];
  const SharedStateMessage m1 = pair_method.Outgoing(agents_[0], 2, t_);
  const SharedStateMessage m2 = pair_method.Outgoing(agents_[1], 1, t_);
  const filters::Belief consensus = pair_method.PairConsensus(m1, m2);
  listener.CatchUp(t_);
  adopting.Passive(listener, {m1, m2});
  const filters::Belief after = listener.Marginal({1});
  const Partition robot_1 = MakePartition(consensus.mean, {1});
  EXPECT_LT(after.mean.Minus(consensus.mean.Subset(robot_1.shared_keys)).norm(), 1e-12);
  EXPECT_LT(
      (after.covariance - consensus.covariance(robot_1.shared_indices, robot_1.shared_indices))
          .cwiseAbs()
          .maxCoeff(),
      1e-12);
}

// An exchange whose shared state holds the listener itself (robot 3 hears
// messages over robots 1 and 3, as in a graph with loops): with
// kNeighboursOnly its own block, uncorrelated with robot 1's, stays as it
// was; with kOverlap it is fused too.
TEST_F(AgentTest, APassiveListenerOfNeighboursOnlyLeavesAnUncorrelatedOwnBlock) {
  Agent& listener = agents_[2];  // holds 1 and 3
  listener.CatchUp(t_);
  filters::Belief belief = listener.FullBelief();
  belief.covariance.block(0, 3, 3, 3).setZero();
  belief.covariance.block(3, 0, 3, 3).setZero();
  listener.SetBelief(belief);
  std::vector<SharedStateMessage> heard = ExchangeOf(agents_[0].Marginal({1, 3}));
  heard[1].mean = heard[1].mean.Plus(Eigen::VectorXd::Constant(6, 0.01));
  const auto own_block_moves = [&](PassiveFusion fusion) {
    listener.SetBelief(belief);
    ProposedConsensus(graph_, CiOptions{}, {fusion, std::nullopt}).Passive(listener, heard);
    EXPECT_EQ(listener.rejected().size(), 0u);
    EXPECT_LT(listener.Marginal({1}).covariance.trace(),
              belief.covariance.topLeftCorner(3, 3).trace());
    const filters::Belief own = listener.Marginal({3});
    return own.mean.Minus(belief.mean.Subset({{3, 0}})).norm() +
           (own.covariance - belief.covariance.bottomRightCorner(3, 3)).norm();
  };
  EXPECT_LT(own_block_moves(PassiveFusion::kNeighboursOnly), 1e-12);
  EXPECT_GT(own_block_moves(PassiveFusion::kOverlap), 1e-6);
}

TEST(PassiveFusionTest, ParsesItsNamesAndRejectsOthers) {
  for (PassiveFusion fusion :
       {PassiveFusion::kOverlap, PassiveFusion::kNeighboursOnly, PassiveFusion::kAdopt}) {
    EXPECT_EQ(ParsePassiveFusion(ToString(fusion)), fusion);
  }
  EXPECT_THROW(ParsePassiveFusion("all"), std::invalid_argument);
}

// The SoTA inflates the whole covariance: a unique state uncorrelated with
// the shared ones comes out divided by w.
TEST_F(AgentTest, SotaInflatesTheUniqueStatesToo) {
  Agent& a = agents_[0];  // holds 1, 2, 3; exchange with 2: robot 3 is unique
  filters::Belief belief = a.FullBelief();
  belief.covariance.block(0, 6, 6, 3).setZero();
  belief.covariance.block(6, 0, 3, 6).setZero();
  a.SetBelief(belief);
  const SotaConsensus sota(0.99);
  const SharedStateMessage from_b = sota.Outgoing(agents_[1], 1, t_);
  sota.Direct(a, sota.Outgoing(a, 2, t_), from_b);
  const Eigen::MatrixXd unique_after = a.FullBelief().covariance.bottomRightCorner(3, 3);
  const Eigen::MatrixXd unique_before = belief.covariance.bottomRightCorner(3, 3);
  EXPECT_LT((unique_after - unique_before / 0.99).norm(), 1e-15);
  const double shared_before = belief.covariance.topLeftCorner(6, 6).trace();
  // The shared states: inflated by 1/w, then the pseudomeasurement (weighted
  // 1 - w) takes back a little of it.
  EXPECT_LT(a.FullBelief().covariance.topLeftCorner(6, 6).trace(), shared_before / 0.99);
}

// A SoTA listener that overhears both messages of an exchange, each carrying
// exactly its own belief of the overlap (the same information three times,
// so the exact fusion is that belief), must not come out more confident
// than it: its fused covariance of the overlap is at least the belief's in
// the positive semi-definite order (the weights sum to one; with 1 - w per
// message they would sum to 1.01 and shrink it by 1/1.01).
TEST_F(AgentTest, SotaListenerHearingItsOwnBeliefTwiceIsNoMoreConfident) {
  Agent& listener = agents_[2];  // holds 1 and 3; the exchange is (1, 2)
  listener.CatchUp(t_);
  const filters::Belief own = listener.Marginal({1});
  const std::vector<SharedStateMessage> heard = ExchangeOf(own);
  const SotaConsensus sota(0.99);
  sota.Passive(listener, heard);
  ASSERT_EQ(listener.rejected().size(), 0u);
  const filters::Belief after = listener.Marginal({1});
  EXPECT_LT(after.mean.Minus(own.mean).norm(), 1e-12);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> excess(after.covariance - own.covariance);
  EXPECT_GT(excess.eigenvalues().minCoeff(), -1e-12 * own.covariance.norm());
}

// strategy.h: a listener that holds none of the overheard blocks is left as
// it was, its covariance not inflated.
TEST_F(AgentTest, SotaListenerHoldingNoneOfTheBlocksKeepsItsBelief) {
  Agent& listener = agents_[2];  // holds 1 and 3
  listener.CatchUp(t_);
  const filters::Belief before = listener.FullBelief();
  SharedStateMessage foreign;  // robot 2's belief of itself only, sent to robot 1
  foreign.sender = 2;
  foreign.partner = 1;
  foreign.time = t_;
  const filters::Belief own_2 = agents_[1].Marginal({2});
  foreign.mean = own_2.mean;
  foreign.covariance = own_2.covariance;
  const SotaConsensus sota(0.99);
  sota.Passive(listener, {foreign});
  ExpectSameBelief(listener.FullBelief(), before, 0.0);
  EXPECT_EQ(listener.rejected().size(), 0u);
}

TEST_F(AgentTest, BadInputsAndRmisOfTheFutureOrAnotherKindAreCounted) {
  Agent& b = agents_[1];  // holds 1, 2
  const filters::Belief before = b.FullBelief();
  b.OnInput(Eigen::Vector2d(std::nan(""), 1.0), 0.01, t_ + 0.01);
  b.OnInput(Eigen::Vector2d(0.1, 1.0), 0.0, t_ + 0.01);
  RmiMessage future;  // ends 0.5 s after its broadcast
  future.sender = 1;
  future.time = t_;
  Planar(future).start_time = b.BlockTime(1);
  Planar(future).duration = 0.5;
  Planar(future).covariance = 1e-6 * Eigen::Matrix3d::Identity();
  EXPECT_FALSE(b.OnRmi(future));
  RmiMessage imu;  // an IMU RMI for a planar robot
  imu.sender = 1;
  imu.time = t_;
  imu.rmi = filters::ImuPreintegrator::Zero(b.BlockTime(1), 0.0,
                                            filters::ImuPreintegrator::VarianceRate::Ones());
  EXPECT_FALSE(b.OnRmi(imu));
  ExpectSameBelief(b.FullBelief(), before, 0.0);
  EXPECT_EQ(b.rejected().at("input/non_finite"), 2);
  EXPECT_EQ(b.rejected().at("rmi/malformed"), 2);
}

TEST_F(AgentTest, BadMessagesAreRejectedCountedAndChangeNothing) {
  const ProposedConsensus proposed(graph_, CiOptions{});
  Agent& b = agents_[1];  // holds 1, 2
  const SharedStateMessage good = proposed.Outgoing(agents_[0], 2, t_);

  RmiMessage rmi;
  rmi.time = t_;
  Planar(rmi).start_time = b.BlockTime(1);
  Planar(rmi).duration = 0.02;
  Planar(rmi).covariance = 1e-6 * Eigen::Matrix3d::Identity();
  rmi.sender = 7;  // not in the team
  EXPECT_FALSE(b.OnRmi(rmi));
  rmi.sender = 3;  // not held by robot 2
  EXPECT_FALSE(b.OnRmi(rmi));
  rmi.sender = 1;
  Planar(rmi).delta(0, 2) = std::nan("");
  EXPECT_FALSE(b.OnRmi(rmi));
  Planar(rmi).delta = lie::SE2::Identity();
  Planar(rmi).start_time = 0.0;
  Planar(rmi).duration = 0.01;  // ends before the block's time
  EXPECT_FALSE(b.OnRmi(rmi));

  // The same RMI twice: the second would apply the motion again.
  RmiMessage repeat;
  repeat.sender = 1;
  repeat.time = t_ + 0.02;
  Planar(repeat).start_time = b.BlockTime(1);
  Planar(repeat).duration = 0.02;
  Planar(repeat).covariance = 1e-6 * Eigen::Matrix3d::Identity();
  Planar(repeat).delta = lie::SE2::Make(0.01, Eigen::Vector2d(0.02, 0.0));
  EXPECT_TRUE(b.OnRmi(repeat));
  const filters::Belief after_first = b.FullBelief();
  EXPECT_FALSE(b.OnRmi(repeat));
  ExpectSameBelief(b.FullBelief(), after_first, 0.0);

  SharedStateMessage bad = good;
  bad.sender = 0;
  proposed.Direct(b, proposed.Outgoing(b, 1, t_), bad);
  bad = good;
  bad.covariance(0, 0) = -1.0;
  proposed.Direct(b, proposed.Outgoing(b, 1, t_), bad);
  bad = good;
  bad.covariance(1, 1) = std::nan("");
  proposed.Direct(b, proposed.Outgoing(b, 1, t_), bad);
  bad = proposed.Outgoing(agents_[0], 3, t_);  // the shared state (1, 3): robot 2 lacks 3
  proposed.Direct(b, proposed.Outgoing(b, 1, t_), bad);
  bad = good;
  bad.time = t_ - 0.5;
  proposed.Direct(b, proposed.Outgoing(b, 1, t_), bad);

  bad = good;
  bad.sender = 3;  // not the partner of this exchange
  bad.time = b.time();
  proposed.Direct(b, proposed.Outgoing(b, 1, t_), bad);

  ExpectSameBelief(b.FullBelief(), after_first, 0.0);
  const std::map<std::string, long> rejected = b.rejected();
  const auto count = [&](const std::string& key) {
    const auto it = rejected.find(key);
    return it == rejected.end() ? 0L : it->second;
  };
  EXPECT_EQ(count("rmi/sender_unknown"), 1);
  EXPECT_EQ(count("rmi/unknown_block"), 1);
  EXPECT_EQ(count("rmi/non_finite"), 1);
  EXPECT_EQ(count("rmi/older_than_state"), 2);  // the early one and the repeat
  EXPECT_EQ(count("consensus/sender_unknown"), 1);
  EXPECT_EQ(count("consensus/not_positive_definite"), 1);
  EXPECT_EQ(count("consensus/non_finite"), 1);
  EXPECT_EQ(count("consensus/unknown_block"), 1);
  EXPECT_EQ(count("consensus/older_than_state"), 1);
  EXPECT_EQ(count("consensus/malformed"), 1);
}

}  // namespace
}  // namespace dclipse::consensus
