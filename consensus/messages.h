// The messages robots exchange (ARCHITECTURE.md, "The paper's algorithm,
// mapped to code", steps 4-6), their wire format and their validation:
//
//   RmiMessage          a robot's preintegrated interoceptive inputs since its
//                       previous broadcast, Eq. (neigh_odom): the RMI of its
//                       kind (planar odometry, or IMU with its bias Jacobian);
//   SharedStateMessage  a belief (mean, tangent covariance) over some robots'
//                       state blocks of any group: the pair's shared state
//                       (proposed method) or the sender's full state (SoTA).
//
// The pieces: the encoding primitives (consensus/wire.h), one codec per
// group element and per RMI kind (messages.cc), and the semantic checks
// (Check, below), which never depend on the encoding.
//
// Wire format, version 1. All integers and doubles are little-endian
// (doubles as their IEEE-754 bits), independent of the host. Every message
// starts with a 1-byte format version (kWireVersion = 1) and a 1-byte
// message type (1: RMI, 2: shared state); a receiver rejects another version.
// Symmetric matrices are sent as their upper triangle, row by row: P(0,0),
// P(0,1), .., P(0,n-1), P(1,1), .., P(n-1,n-1), n(n+1)/2 doubles, and
// mirrored on decode (the lower triangle is never sent).
//
//   RMI
//     u8    version = 1
//     u8    type = 1
//     i32   sender
//     f64   time
//     u8    RMI kind: 1 planar (factors::Se2Rmi), 2 IMU (factors::ImuRmi)
//     planar (103 bytes in all):
//       SE2 delta (heading, x, y)                                  24 bytes
//       f64x6    covariance, upper triangle of the 3x3 [phi, x, y]
//     IMU (1575 bytes in all):
//       SE23 delta (quaternion, v, r, as a block payload below)    80 bytes
//       f64x120  covariance, upper triangle of the 15x15
//                [delta Delta (9); b_q - b_p (6)]
//       f64x54   bias Jacobian H = dDelta/db (9x6), column by column
//       f64x6    bias b_bar at which it was integrated ([gyro; accel])
//       f64x3    gravity
//     f64   start_time
//     f64   duration
//
//   Shared state (26 + sum of blocks + 8 n(n+1)/2 bytes)
//     u8    version = 1
//     u8    type = 2
//     i32   sender
//     i32   partner
//     f64   time
//     u32   number of blocks k
//     u32   covariance dimension n (the mean's tangent dimension when valid)
//     k blocks, in the mean's order, each:
//       i32 robot, i32 part     the BlockKey; its step is 0 (a shared state
//                               is about the present: the senders' current
//                               blocks), so the format carries none
//       u8  GroupKind           0 SO2, 1 SE2, 2 SO3, 3 SE3, 4 SE23, 5 Euclidean
//       payload:
//         SO2        f64 angle                                     8 bytes
//         SE2        f64 heading, x, y                            24 bytes
//         SO3        f64 quaternion w, x, y, z                    32 bytes
//         SE3        quaternion, r (3)                            56 bytes
//         SE23       quaternion, v (3), r (3)                     80 bytes
//         Euclidean  u16 size m, f64 x m entries              2 + 8m bytes
//     f64 x n(n+1)/2   covariance, upper triangle
//
// Angles are atan2(C(1,0), C(0,0)), decoded with Rotation2 / SE2::Make.
// Quaternions are unit, with w >= 0 (q and -q are the same rotation),
// decoded renormalized (an exact rotation to rounding). So an SE2 state of k
// blocks takes 26 + 33 k + 8 (3k)(3k+1)/2 bytes.
//
// Contract:
//  - Serialize encodes any message, including one that Check rejects
//    (non-finite entries travel as they are), so that receivers can report
//    it; it throws std::invalid_argument only for what the format cannot
//    hold: a non-square covariance, a Euclidean block of more than 65535
//    entries, more than 2^32 - 1 blocks, a block whose key has a nonzero
//    step.
//  - Deserialize* throw std::invalid_argument with the function name and the
//    reason ("truncated at byte 37 ...", "wire format version 2 ...",
//    "unknown message type 9", "unknown RMI kind 3 ...", "unknown group kind
//    7 ...", "3 trailing bytes ...", "quaternion ... has norm ...",
//    "duplicate block ...") on malformed input, and never read out of bounds
//    or allocate more than the input's size implies. A decoded message is
//    not validated: call Check.
//  - SerializedSize(m) == Serialize(m).size(), computed without allocating;
//    it throws where Serialize throws.
//  - Check validates a message without knowing the receiver, returning the
//    first problem found (see MessageProblem for the reason keys).
#ifndef DCLIPSE_CONSENSUS_MESSAGES_H_
#define DCLIPSE_CONSENSUS_MESSAGES_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "factors/relative_motion.h"
#include "lie/composite.h"

namespace dclipse::consensus {

// The wire format's version, the first byte of every message.
constexpr std::uint8_t kWireVersion = 1;

// The relative motion increment a robot shares, of its kind: planar
// odometry (its pose block X_q = X_p Delta Exp(w)) or an IMU's (pose and
// biases, with the bias Jacobian for the first-order correction).
using Rmi = std::variant<factors::Se2Rmi, factors::ImuRmi>;
enum class RmiKind : std::uint8_t { kPlanar = 1, kImu = 2 };
RmiKind KindOf(const Rmi& rmi);
double StartTime(const Rmi& rmi);
double Duration(const Rmi& rmi);
double EndTime(const Rmi& rmi);

// A robot's preintegrated inputs since its previous broadcast
// (Eq. (neigh_odom)).
struct RmiMessage {
  int sender = 0;     // robot id, 1..N
  double time = 0.0;  // broadcast time, s
  Rmi rmi;
};

// A belief over some robots' state blocks: what a robot broadcasts in a
// consensus exchange with `partner` (proposed method: the pair's shared
// state; SoTA: the sender's full state). The covariance is over the mean's
// stacked tangent vector (right perturbation).
struct SharedStateMessage {
  int sender = 0;     // robot id, 1..N
  int partner = 0;    // the other robot of the exchange, 1..N, != sender
  double time = 0.0;  // time of the belief, s
  lie::CompositeState mean;
  Eigen::MatrixXd covariance;
};

// The message type byte that starts every serialized message.
enum class MessageType : std::uint8_t { kRmi = 1, kSharedState = 2 };

std::vector<std::uint8_t> Serialize(const RmiMessage& message);
std::vector<std::uint8_t> Serialize(const SharedStateMessage& message);

RmiMessage DeserializeRmi(const std::vector<std::uint8_t>& bytes);
SharedStateMessage DeserializeSharedState(const std::vector<std::uint8_t>& bytes);

std::size_t SerializedSize(const RmiMessage& message);
std::size_t SerializedSize(const SharedStateMessage& message);

// The outcome of Check: ok() or a short machine-readable reason key with a
// human-readable detail. Reason keys:
//   sender_unknown         sender not in 1..num_robots
//   partner_unknown        partner not in 1..num_robots, or the sender itself
//   robot_unknown          a mean block of a robot not in 1..num_robots
//   non_finite             a NaN or infinity in a time, the mean or covariance,
//                          or an IMU RMI's bias Jacobian, bias or gravity
//   malformed              covariance of the wrong size, a negative
//                          RMI duration, a mean of tangent dimension 0,
//                          an RMI of another kind than the receiver's
//                          robots (counted by the agent)
//   not_on_group           a rotation that is not orthonormal with det +1 (to
//                          1e-6), or a homogeneous matrix whose last rows are
//                          not [0 I]
//   not_positive_definite  covariance not symmetric, or not positive
//                          definite (shared state) / not positive
//                          semi-definite (RMI: a zero-duration or zero RMI has
//                          a zero or singular covariance), by the rules of
//                          lie/matrix_checks.h
// Within each message the mean (or RMI increment and fields) is checked
// before the covariance.
struct MessageProblem {
  std::string reason;
  std::string detail;
  bool ok() const { return reason.empty(); }
};

MessageProblem Check(const RmiMessage& message, int num_robots);
MessageProblem Check(const SharedStateMessage& message, int num_robots);

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_MESSAGES_H_
