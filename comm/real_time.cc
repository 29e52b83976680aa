#include "comm/real_time.h"

#include <algorithm>
#include <string>

#include "consensus/wire.h"

namespace dclipse::comm {
namespace {

constexpr std::uint8_t kReadyKind = 3;  // after comm/lockstep.cc's tick and ack

}  // namespace

std::vector<std::uint8_t> EncodeReady(WallTime ready) {
  consensus::wire::ByteWriter out(1 + 8);
  out.U8(kReadyKind);
  out.I64(std::chrono::duration_cast<std::chrono::nanoseconds>(ready.time_since_epoch()).count());
  return out.Take();
}

WallTime DecodeReady(const std::vector<std::uint8_t>& bytes) {
  consensus::wire::ByteReader in(bytes, "DecodeReady");
  const std::uint8_t kind = in.U8("kind");
  if (kind != kReadyKind) {
    in.Fail("kind " + std::to_string(kind) + " where " + std::to_string(kReadyKind) +
            " was expected");
  }
  const std::int64_t nanoseconds = in.I64("ready");
  in.ExpectEnd();
  return WallTime(
      std::chrono::duration_cast<WallTime::duration>(std::chrono::nanoseconds(nanoseconds)));
}

WallTime AgreeOnStart(DdsNode& node, Mailbox& mailbox, int num_robots,
                      std::chrono::milliseconds margin) {
  WallTime latest = std::chrono::system_clock::now();
  node.Write(DdsTopic::kClock, EncodeReady(latest), {});
  for (int robot = 1; robot <= num_robots; ++robot) {
    if (robot == node.robot()) continue;
    latest = std::max(latest, DecodeReady(mailbox.Await(DdsTopic::kClock, robot, 1).bytes));
  }
  return latest + margin;
}

}  // namespace dclipse::comm
