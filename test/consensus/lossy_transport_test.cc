// LossyTransport: what it loses (each delivery independently, at each kind's
// probability or late past the deadline, reproducibly from its generator),
// what it keeps (the inner
// transport's copy and the receivers' order) and what it refuses.
#include "consensus/lossy_transport.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "consensus/bus.h"
#include "filters/preintegration.h"

namespace dclipse::consensus {
namespace {

RmiMessage AnRmi() {
  RmiMessage message;
  message.sender = 1;
  message.time = 0.02;
  message.rmi = filters::UnicyclePreintegrator::Zero(0.0, 0.02, Eigen::Vector3d(1.0, 1.0, 1.0));
  return message;
}

SharedStateMessage AConsensusMessage() {
  SharedStateMessage message;
  message.sender = 1;
  message.partner = 2;
  message.time = 0.1;
  message.mean.Add<lie::SE2>({1, 0}, lie::SE2::Identity());
  message.covariance = Eigen::Matrix3d::Identity();
  return message;
}

const std::vector<int> kReceivers = {2, 3, 4, 5, 6, 7, 8, 9};

LossyTransport Lossy(LossProbabilities loss, std::uint64_t seed = 7) {
  return LossyTransport(std::make_unique<MessageBus>(), loss, std::mt19937_64(seed));
}

TEST(LossyTransportTest, WithoutLossEveryReceiverGetsTheBussCopy) {
  LossyTransport lossy = Lossy({0.0, 0.0});
  MessageBus bus;
  const Delivery<RmiMessage> rmi = lossy.Send(AnRmi(), kReceivers);
  EXPECT_EQ(rmi.receivers, kReceivers);
  EXPECT_EQ(Serialize(rmi.message), Serialize(bus.Send(AnRmi(), kReceivers).message));
  const Delivery<SharedStateMessage> state = lossy.Send(AConsensusMessage(), kReceivers);
  EXPECT_EQ(state.receivers, kReceivers);
  EXPECT_EQ(state.message.covariance, AConsensusMessage().covariance);
  const TransportStats stats = lossy.stats();
  EXPECT_EQ(stats.lost, 0);
  EXPECT_EQ(stats.messages, 2);
  EXPECT_EQ(stats.bytes,
            bus.stats().bytes + static_cast<long>(Serialize(AConsensusMessage()).size()));
}

TEST(LossyTransportTest, CertainLossReachesNobodyAndCountsEveryDelivery) {
  LossyTransport lossy = Lossy({1.0, 1.0});
  EXPECT_TRUE(lossy.Send(AnRmi(), kReceivers).receivers.empty());
  EXPECT_TRUE(lossy.Send(AConsensusMessage(), kReceivers).receivers.empty());
  EXPECT_EQ(lossy.stats().lost, 2 * static_cast<long>(kReceivers.size()));
  EXPECT_EQ(lossy.stats().messages, 2);  // sent all the same
}

// Over 40,000 deliveries per kind, the share lost is each kind's probability
// within 5 standard deviations of the binomial, the survivors keep their
// order, and the other kind is untouched.
TEST(LossyTransportTest, EachKindLosesItsShareIndependently) {
  for (const LossProbabilities loss :
       {LossProbabilities{0.1, 0.0}, LossProbabilities{0.0, 0.3}, LossProbabilities{0.3, 0.1}}) {
    LossyTransport lossy = Lossy(loss);
    long rmi_arrived = 0, state_arrived = 0, sends = 5000;
    for (long k = 0; k < sends; ++k) {
      const std::vector<int> rmi = lossy.Send(AnRmi(), kReceivers).receivers;
      const std::vector<int> state = lossy.Send(AConsensusMessage(), kReceivers).receivers;
      EXPECT_TRUE(std::is_sorted(rmi.begin(), rmi.end()));
      EXPECT_TRUE(std::is_sorted(state.begin(), state.end()));
      rmi_arrived += static_cast<long>(rmi.size());
      state_arrived += static_cast<long>(state.size());
    }
    const double deliveries = static_cast<double>(sends * kReceivers.size());
    for (const auto& [arrived, p] :
         {std::pair{rmi_arrived, loss.rmi}, std::pair{state_arrived, loss.consensus}}) {
      const double lost_share = 1.0 - arrived / deliveries;
      EXPECT_NEAR(lost_share, p, 5.0 * std::sqrt(p * (1.0 - p) / deliveries) + 1e-15)
          << "probabilities " << loss.rmi << ", " << loss.consensus;
    }
    EXPECT_EQ(lossy.stats().lost, static_cast<long>(2 * deliveries) - rmi_arrived - state_arrived);
  }
}

TEST(LossyTransportTest, TheSameSeedLosesTheSameDeliveries) {
  const auto pattern = [](std::uint64_t seed) {
    LossyTransport lossy = Lossy({0.3, 0.3}, seed);
    std::vector<std::vector<int>> arrived;
    for (int k = 0; k < 50; ++k) arrived.push_back(lossy.Send(AnRmi(), kReceivers).receivers);
    return arrived;
  };
  EXPECT_EQ(pattern(7), pattern(7));
  EXPECT_NE(pattern(7), pattern(8));
}

// A delivery delayed beyond the deadline is late and lost: with an
// exponential delay of mean m and deadline d that is exp(-d / m) of those
// not lost at random, within 5 standard deviations over 40,000 deliveries;
// and a zero mean draws nothing, so that the loss draws are those without a
// delay model.
TEST(LossyTransportTest, DeliveriesDelayedPastTheDeadlineAreLost) {
  const DelayModel delay{0.05, 0.1};
  for (const double p : {0.0, 0.2}) {
    LossyTransport lossy(std::make_unique<MessageBus>(), {0.0, p}, std::mt19937_64(11), delay);
    long arrived = 0, sends = 5000;
    for (long k = 0; k < sends; ++k) {
      arrived += static_cast<long>(lossy.Send(AConsensusMessage(), kReceivers).receivers.size());
    }
    const double deliveries = static_cast<double>(sends * kReceivers.size());
    const double kept = (1.0 - p) * (1.0 - std::exp(-delay.deadline_s / delay.mean_s));
    EXPECT_NEAR(arrived / deliveries, kept, 5.0 * std::sqrt(kept * (1.0 - kept) / deliveries));
    EXPECT_EQ(lossy.stats().lost, static_cast<long>(deliveries) - arrived);
  }
  const auto pattern = [](DelayModel model) {
    LossyTransport lossy(std::make_unique<MessageBus>(), {0.3, 0.3}, std::mt19937_64(7), model);
    std::vector<std::vector<int>> arrived;
    for (int k = 0; k < 50; ++k) arrived.push_back(lossy.Send(AnRmi(), kReceivers).receivers);
    return arrived;
  };
  EXPECT_EQ(pattern(DelayModel{0.0, 0.1}), pattern(DelayModel{0.0, 5.0}));
  EXPECT_NE(pattern(DelayModel{0.0, 0.1}), pattern(DelayModel{0.1, 0.1}));
}

TEST(LossyTransportTest, BadProbabilitiesAndAMissingTransportAreRefused) {
  for (const double bad :
       {-0.1, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_THROW(LossyTransport(std::make_unique<MessageBus>(), {}, std::mt19937_64(1), {bad, 0.1}),
                 std::invalid_argument)
        << "mean delay " << bad;
    EXPECT_THROW(
        LossyTransport(std::make_unique<MessageBus>(), {}, std::mt19937_64(1), {0.01, bad}),
        std::invalid_argument)
        << "deadline " << bad;
  }
  EXPECT_THROW(LossyTransport(std::make_unique<MessageBus>(), {}, std::mt19937_64(1), {0.01, 0.0}),
               std::invalid_argument);
  for (const double bad : {-0.1, 1.1, std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_THROW(Lossy({bad, 0.0}), std::invalid_argument) << bad;
    EXPECT_THROW(Lossy({0.0, bad}), std::invalid_argument) << bad;
  }
  EXPECT_THROW(LossyTransport(nullptr, {0.1, 0.1}, std::mt19937_64(1)), std::invalid_argument);
}

}  // namespace
}  // namespace dclipse::consensus
