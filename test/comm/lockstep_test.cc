// The lockstep pieces (comm/lockstep.h): the clock messages' codecs, and the
// mailbox that hands out samples by (topic, sender, number) whatever order
// they arrive in, on two nodes of this process over the loopback interface.
#include "comm/lockstep.h"

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

namespace dclipse::comm {
namespace {

TEST(LockstepTest, ClockMessagesReadBackAndBadOnesAreErrors) {
  const SyncPoint point{41, 0.82};
  const SyncPoint tick = DecodeTick(EncodeTick(point));
  EXPECT_EQ(tick.sequence, 41);
  EXPECT_EQ(tick.time, 0.82);
  EXPECT_TRUE(DecodeAck(EncodeAck(SyncPoint{})).none());
  EXPECT_THROW(DecodeTick(EncodeAck(point)), std::invalid_argument);  // another kind
  std::vector<std::uint8_t> bytes = EncodeTick(point);
  bytes.pop_back();
  EXPECT_THROW(DecodeTick(bytes), std::invalid_argument);  // truncated
  bytes = EncodeTick(point);
  bytes.push_back(0);
  EXPECT_THROW(DecodeTick(bytes), std::invalid_argument);  // trailing bytes
}

TEST(LockstepTest, AMailboxHandsOutSamplesInAnyOrderAndTimesOut) {
  DdsOptions options;
  options.session = "lockstep-test-" + std::to_string(getpid());
  DdsNode one(1, options);
  DdsNode two(2, options);
  WaitForNodes(one, {2}, std::chrono::milliseconds(5000));
  WaitForNodes(two, {1}, std::chrono::milliseconds(5000));
  EXPECT_EQ(one.MatchedNodes(DdsTopic::kClock), std::vector<int>{2});
  for (std::uint8_t k = 1; k <= 3; ++k) one.Write(DdsTopic::kRmi, {k}, {2});
  one.Write(DdsTopic::kClock, {9}, {0});
  DdsNode foreign(7, options);  // not of a team of 2
  foreign.Write(DdsTopic::kRmi, {0xff}, {2});
  Mailbox mailbox(two, std::chrono::milliseconds(300), 2,
                  [](DdsTopic topic, int) { return topic != DdsTopic::kClock; });
  EXPECT_EQ(mailbox.Await(DdsTopic::kRmi, 1, 3).bytes, (std::vector<std::uint8_t>{3}));
  EXPECT_EQ(mailbox.Await(DdsTopic::kRmi, 1, 1).bytes, (std::vector<std::uint8_t>{1}));
  const DdsSample second = mailbox.Await(DdsTopic::kRmi, 1, 2);
  EXPECT_EQ(second.bytes, (std::vector<std::uint8_t>{2}));
  EXPECT_EQ(second.receivers, (std::vector<int>{2}));
  // Nothing numbered 4 comes; the unwanted clock sample is dropped.
  EXPECT_THROW(mailbox.Await(DdsTopic::kRmi, 1, 4), std::runtime_error);
  EXPECT_THROW(mailbox.Await(DdsTopic::kClock, 1, 1), std::runtime_error);
  EXPECT_EQ(mailbox.dropped(), 1);
  EXPECT_EQ(mailbox.foreign(), 1);
  // Real time: what came after its deadline is dropped once a later number
  // is awaited.
  for (std::uint8_t k = 4; k <= 6; ++k) one.Write(DdsTopic::kRmi, {k}, {2});
  EXPECT_EQ(mailbox.Await(DdsTopic::kRmi, 1, 6).bytes, (std::vector<std::uint8_t>{6}));
  mailbox.DropLate(DdsTopic::kRmi, 1, 6);
  EXPECT_EQ(mailbox.late(), 2);
  EXPECT_FALSE(mailbox.AwaitUntil(DdsTopic::kRmi, 1, 4, std::chrono::steady_clock::now()));
}

// A node that claims another's id: of two samples under one (sender,
// number) the mailbox hands out the first to arrive and drops the second,
// counted (which of the two comes first is the network's).
TEST(LockstepTest, AMailboxDropsASecondSampleUnderOneKey) {
  DdsOptions options;
  options.session = "lockstep-test-impostor-" + std::to_string(getpid());
  DdsNode receiver(2, options);
  DdsNode robot(1, options);
  DdsNode impostor(1, options);
  WaitForNodes(robot, {2}, std::chrono::milliseconds(5000));
  WaitForNodes(impostor, {2}, std::chrono::milliseconds(5000));
  WaitForNodes(receiver, {1}, std::chrono::milliseconds(5000));
  impostor.Write(DdsTopic::kRmi, {0xee}, {2});
  robot.Write(DdsTopic::kRmi, {1}, {2});
  Mailbox mailbox(receiver, std::chrono::milliseconds(300), 2, [](DdsTopic, int) { return true; });
  const DdsSample first = mailbox.Await(DdsTopic::kRmi, 1, 1);
  EXPECT_TRUE(first.bytes == std::vector<std::uint8_t>{0xee} ||
              first.bytes == std::vector<std::uint8_t>{1});
  EXPECT_THROW(mailbox.Await(DdsTopic::kRmi, 1, 2), std::runtime_error);  // takes the second
  EXPECT_EQ(mailbox.dropped(), 1);
  EXPECT_EQ(mailbox.foreign(), 0);
}

}  // namespace
}  // namespace dclipse::comm
