// Real-time replay over DDS (issue 15): robots that each run in a process
// of their own (experiments/robot_process.h) replay a recorded trial at the
// wall clock's rate, as robots on hardware do, with no coordinator. Their
// only agreement is the start: each robot writes a ready sample on the clock
// topic ("dclipse_clock", its clock sample 1) holding the system clock's
// time when it was ready, and once it has every other robot's, the trial's
// time 0 is the latest of them plus a margin, the same instant for every
// robot of the team whose system clocks agree (one machine, or machines
// synchronized by NTP or PTP). Afterwards a robot waits for another's sample
// only until a deadline (experiments/robot_process.h says which).
//
// Contract: a ready sample that does not decode throws std::invalid_argument
// naming the field; AgreeOnStart throws std::runtime_error naming the robot
// whose ready sample did not arrive within the timeout.
#ifndef DCLIPSE_COMM_REAL_TIME_H_
#define DCLIPSE_COMM_REAL_TIME_H_

#include <chrono>
#include <cstdint>
#include <vector>

#include "comm/lockstep.h"

namespace dclipse::comm {

using WallTime = std::chrono::system_clock::time_point;

std::vector<std::uint8_t> EncodeReady(WallTime ready);
WallTime DecodeReady(const std::vector<std::uint8_t>& bytes);

// Writes this node's ready sample and awaits every other robot's 1..N
// (through `mailbox`, which must want them); returns the trial's time 0.
WallTime AgreeOnStart(DdsNode& node, Mailbox& mailbox, int num_robots,
                      std::chrono::milliseconds margin);

}  // namespace dclipse::comm

#endif  // DCLIPSE_COMM_REAL_TIME_H_
