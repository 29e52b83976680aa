// The protocol's rules (consensus/protocol.h) on the 2D simulator's S1 with
// three robots: when RMIs go out and to whom, the schedule of exchanges,
// agreement of the pair, passive listening on and off, and bad arguments.
#include "consensus/protocol.h"

#include <cmath>
#include <functional>
#include <memory>
#include <stdexcept>
#include <utility>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "consensus/bus.h"
#include "consensus/strategy.h"
#include "datasets/sim2d.h"
#include "experiments/distributed.h"
#include "experiments/simulated_trial.h"

namespace dclipse::consensus {
namespace {

// What was sent, through a MessageBus.
struct Sent {
  bool rmi = false;
  int sender = 0;
  int partner = 0;
  double time = 0.0;
};

// Whether the delivery of what `sent` describes to `receiver` is lost.
using LossRule = std::function<bool(const Sent& sent, int receiver)>;

// Records what was sent and loses the deliveries `lose` names (none by
// default).
class RecordingTransport final : public Transport {
 public:
  explicit RecordingTransport(std::vector<Sent>* log, LossRule lose = {})
      : log_(log), lose_(std::move(lose)) {}
  Delivery<RmiMessage> Send(const RmiMessage& message, std::vector<int> receivers) override {
    return Lose({true, message.sender, 0, message.time}, bus_.Send(message, std::move(receivers)));
  }
  Delivery<SharedStateMessage> Send(const SharedStateMessage& message,
                                    std::vector<int> receivers) override {
    return Lose({false, message.sender, message.partner, message.time},
                bus_.Send(message, std::move(receivers)));
  }
  TransportStats stats() const override { return bus_.stats(); }

 private:
  template <class Message>
  Delivery<Message> Lose(const Sent& sent, Delivery<Message> delivery) {
    log_->push_back(sent);
    if (!lose_) return delivery;
    std::vector<int> arrived;
    for (int receiver : delivery.receivers) {
      if (!lose_(sent, receiver)) arrived.push_back(receiver);
    }
    delivery.receivers = arrived;
    return delivery;
  }

  std::vector<Sent>* log_;
  LossRule lose_;
  MessageBus bus_;
};

class ProtocolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = datasets::Scenario("S1", 3);
    config_.duration_s = 1.0;
    trial_ = std::make_unique<experiments::Sim2dTeamTrial>(datasets::Simulate(config_, 3, 0));
    events_ = experiments::AllEvents(*trial_);
  }

  std::unique_ptr<Protocol> Make(bool passive_listening, LossRule lose = {}) {
    ProtocolOptions options;
    options.passive_listening = passive_listening;
    return std::make_unique<Protocol>(
        graph_, experiments::MakeAgents(*trial_, graph_, AgentOptions{}),
        std::make_unique<ProposedConsensus>(graph_, CiOptions{}),
        std::make_unique<RecordingTransport>(&sent_, std::move(lose)), options);
  }

  // Delivers the events up to time t.
  void RunTo(Protocol& protocol, double t) {
    for (; next_ < events_.size() && events_[next_].time <= t + 1e-9; ++next_) {
      experiments::Deliver(events_[next_], protocol);
    }
  }
  // Delivers the events before the next exchange slot; returns false if
  // there is none.
  bool RunToSlot(Protocol& protocol) {
    for (; next_ < events_.size(); ++next_) {
      if (std::holds_alternative<experiments::ExchangeSlot>(events_[next_].data)) return true;
      experiments::Deliver(events_[next_], protocol);
    }
    return false;
  }

  datasets::Sim2dConfig config_;
  std::unique_ptr<experiments::Sim2dTeamTrial> trial_;
  std::vector<experiments::TeamEvent> events_;
  CommGraph graph_ = CommGraph::Star(3);
  std::vector<Sent> sent_;
  size_t next_ = 0;
};

TEST_F(ProtocolTest, EveryRobotSendsItsRmiOncePerRangingEpochAndBeforeEachExchange) {
  auto protocol = Make(true);
  RunTo(*protocol, 1.0);
  int rmis = 0;
  for (const Sent& s : sent_) {
    if (!s.rmi) continue;
    ++rmis;
    // On the 50 Hz ranging grid (the exchange slots, 10 Hz, lie on it).
    EXPECT_NEAR(s.time * 50.0, std::round(s.time * 50.0), 1e-9) << "RMI at " << s.time;
  }
  EXPECT_EQ(rmis, 50 * 3);  // 50 epochs in 1 s, every robot moved since its last
  // No robot sends two RMIs at one instant.
  for (size_t a = 0; a < sent_.size(); ++a) {
    for (size_t b = a + 1; b < sent_.size(); ++b) {
      if (sent_[a].rmi && sent_[b].rmi && sent_[a].sender == sent_[b].sender) {
        EXPECT_GT(std::abs(sent_[a].time - sent_[b].time), 1e-9);
      }
    }
  }
}

TEST_F(ProtocolTest, ExchangesFollowTheScheduleAndThePairAgrees) {
  auto protocol = Make(true);
  RunTo(*protocol, 0.1);  // up to and with the first slot: edge (1, 2)
  ASSERT_EQ(protocol->exchanges(), 1);
  std::vector<std::pair<int, int>> consensus_messages;
  for (const Sent& s : sent_) {
    if (!s.rmi) consensus_messages.emplace_back(s.sender, s.partner);
  }
  EXPECT_EQ(consensus_messages, (std::vector<std::pair<int, int>>{{1, 2}, {2, 1}}));
  const filters::Belief a = protocol->agent(1).Marginal({1, 2});
  const filters::Belief b = protocol->agent(2).Marginal({1, 2});
  EXPECT_LE(a.mean.Minus(b.mean).norm(), 1e-9);
  EXPECT_LE((a.covariance - b.covariance).cwiseAbs().maxCoeff(), 1e-9);

  RunTo(*protocol, 0.3);  // slots 2 and 3: (1, 3), (1, 2)
  EXPECT_EQ(protocol->exchanges(), 3);
  consensus_messages.clear();
  for (const Sent& s : sent_) {
    if (!s.rmi) consensus_messages.emplace_back(s.sender, s.partner);
  }
  EXPECT_EQ(consensus_messages,
            (std::vector<std::pair<int, int>>{{1, 2}, {2, 1}, {1, 3}, {3, 1}, {1, 2}, {2, 1}}));
  // Each consensus message is the pair's shared state, two planar poses:
  // 26 + 2 * 33 + 8 * 21 bytes (consensus/messages.h), not a full state.
  EXPECT_EQ(protocol->transport().stats().state_bytes, 6 * 260);
}

// Robot 3 holds robot 1, which the exchange (1, 2) is about: it listens
// when passive listening is on, and is left alone when it is off.
TEST_F(ProtocolTest, PassiveListeningChangesTheListenerOnlyWhenOn) {
  for (const bool passive : {false, true}) {
    next_ = 0;
    auto protocol = Make(passive);
    ASSERT_TRUE(RunToSlot(*protocol));  // every sensor up to the first slot's instant
    const filters::Belief before = protocol->agent(3).FullBelief();
    RunTo(*protocol, events_[next_].time);  // the slot: exchange (1, 2)
    ASSERT_EQ(protocol->exchanges(), 1);
    const filters::Belief after = protocol->agent(3).FullBelief();
    if (passive) {
      // Robot 3's belief of robot 1 (its first block) tightens.
      EXPECT_LT(after.covariance.topLeftCorner(3, 3).trace(),
                before.covariance.topLeftCorner(3, 3).trace());
    } else {
      EXPECT_EQ(after.mean.Minus(before.mean).norm(), 0.0);
      EXPECT_EQ(after.covariance, before.covariance);
    }
  }
}

bool SameBelief(const filters::Belief& a, const filters::Belief& b) {
  return a.mean.Minus(b.mean).norm() == 0.0 && a.covariance == b.covariance;
}

// Exchange (1, 2) at the first slot, robot 2's message lost on its way to
// robot 1 (the consensus message of robot `lost_from` to `lost_to`): the
// robot that missed its partner's message keeps its belief, the partner and
// the listener fuse.
TEST_F(ProtocolTest, ARobotThatMissesItsPartnersMessageDoesNotFuse) {
  for (const auto& [lost_from, lost_to] : {std::pair{2, 1}, std::pair{1, 2}}) {
    next_ = 0;
    const int from = lost_from, to = lost_to;
    auto protocol = Make(true, [from, to](const Sent& sent, int receiver) {
      return !sent.rmi && sent.sender == from && receiver == to;
    });
    ASSERT_TRUE(RunToSlot(*protocol));
    std::vector<filters::Belief> before;
    for (int r = 1; r <= 3; ++r) before.push_back(protocol->agent(r).FullBelief());
    RunTo(*protocol, events_[next_].time);
    ASSERT_EQ(protocol->exchanges(), 1);
    for (int r = 1; r <= 3; ++r) {
      const bool fused = !SameBelief(protocol->agent(r).FullBelief(), before[r - 1]);
      EXPECT_EQ(fused, r != lost_to) << "robot " << r << ", message " << from << " -> " << to;
    }
  }
}

// Robot 3 overhears exchange (1, 2) only if a message reaches it.
TEST_F(ProtocolTest, AListenerFusesOnlyTheMessagesThatReachedIt) {
  auto protocol =
      Make(true, [](const Sent& sent, int receiver) { return !sent.rmi && receiver == 3; });
  ASSERT_TRUE(RunToSlot(*protocol));
  const filters::Belief before = protocol->agent(3).FullBelief();
  RunTo(*protocol, events_[next_].time);
  ASSERT_EQ(protocol->exchanges(), 1);
  EXPECT_TRUE(SameBelief(protocol->agent(3).FullBelief(), before));
}

// Robot 1's RMIs of the first 0.2 s never reach robot 2: robot 2 brings its
// block of robot 1 forward with zero RMIs (at its range measurements and the
// next RMI), rejects nothing, and is less certain of robot 1 than without
// the loss, though no less certain than its prior.
TEST_F(ProtocolTest, ALostRmiIsBridgedByAZeroRmi) {
  auto lossless = Make(true);
  RunTo(*lossless, 0.3);
  next_ = 0;
  auto lossy = Make(true, [](const Sent& sent, int receiver) {
    return sent.rmi && sent.sender == 1 && receiver == 2 && sent.time < 0.2 + 1e-9;
  });
  RunTo(*lossy, 0.3);
  const Agent& robot2 = lossy->agent(2);
  EXPECT_NEAR(robot2.BlockTime(1), lossless->agent(2).BlockTime(1), 1e-12);
  EXPECT_TRUE(robot2.rejected().empty());
  const auto trace_of_robot1 = [](const Agent& agent) {
    return agent.Marginal({1}).covariance.trace();
  };
  EXPECT_GT(trace_of_robot1(robot2), trace_of_robot1(lossless->agent(2)));
  EXPECT_TRUE(robot2.FullBelief().covariance.allFinite());
}

TEST_F(ProtocolTest, BadRobotsAndTeamsAreRejected) {
  auto protocol = Make(true);
  EXPECT_THROW(protocol->OnInput(0, Eigen::Vector2d(0.1, 1.0), 0.01, 0.01), std::invalid_argument);
  EXPECT_THROW(protocol->OnInput(4, Eigen::Vector2d(0.1, 1.0), 0.01, 0.01), std::invalid_argument);
  EXPECT_THROW(protocol->OnInput(1, Eigen::Vector3d(0.1, 1.0, 0.0), 0.01, 0.01),
               std::invalid_argument);
  EXPECT_THROW(protocol->OnExchangeSlot(-1, 0.1), std::invalid_argument);
  EXPECT_TRUE(sent_.empty()) << "a refused slot sent nothing";
  std::vector<Agent> two = experiments::MakeAgents(*trial_, graph_, AgentOptions{});
  two.pop_back();
  EXPECT_THROW(Protocol(graph_, std::move(two), std::make_unique<SotaConsensus>(),
                        std::make_unique<MessageBus>()),
               std::invalid_argument);
  // Agents over another graph's full states (robot 2 would hold 3 as well).
  const CommGraph path(3, {{1, 2}, {2, 3}});
  EXPECT_THROW(Protocol(path, experiments::MakeAgents(*trial_, graph_, AgentOptions{}),
                        std::make_unique<SotaConsensus>(), std::make_unique<MessageBus>()),
               std::invalid_argument);
  // A released protocol takes no more events.
  std::vector<Agent> released = std::move(*protocol).ReleaseAgents();
  EXPECT_EQ(released.size(), 3u);
  EXPECT_THROW(protocol->OnInput(1, Eigen::Vector2d(0.1, 1.0), 0.01, 0.01), std::invalid_argument);
}

}  // namespace
}  // namespace dclipse::consensus
