// The shared-state messages (consensus/messages.h) that the DDS benchmarks
// send, as a team of S1 exchanges them: the proposed method's pair shared
// state, robots 1 and 2's SE(2) poses (260 bytes, the same for every team
// size N), and the SoTA's full state of robot 1, the hub of S1's star graph:
// all N robots' poses (485 bytes for N = 3, 11195 bytes for N = 17).
#ifndef DCLIPSE_BENCHMARKS_SHARED_STATE_MESSAGES_H_
#define DCLIPSE_BENCHMARKS_SHARED_STATE_MESSAGES_H_

#include <Eigen/Core>

#include "consensus/messages.h"
#include "lie/se2.h"

namespace dclipse::benchmarks {

// Robot 1's message to robot 2 over the poses of robots 1..num_robots.
inline consensus::SharedStateMessage SharedStateOfRobots(int num_robots) {
  consensus::SharedStateMessage message;
  message.sender = 1;
  message.partner = 2;
  message.time = 1.0;
  for (int r = 1; r <= num_robots; ++r) {
    message.mean.Add<lie::SE2>(
        {r, 0}, lie::SE2::Make(0.3 - 1.5 * (r - 1),
                               Eigen::Vector2d(1.0 - 0.5 * (r - 1), -2.0 + 6.0 * (r - 1))));
  }
  message.covariance = 1e-3 * Eigen::MatrixXd::Identity(3 * num_robots, 3 * num_robots);
  return message;
}

inline consensus::SharedStateMessage PairSharedState() { return SharedStateOfRobots(2); }

inline consensus::SharedStateMessage FullSharedState(int num_robots) {
  return SharedStateOfRobots(num_robots);
}

}  // namespace dclipse::benchmarks

#endif  // DCLIPSE_BENCHMARKS_SHARED_STATE_MESSAGES_H_
