// The 2D multi-robot simulator of the paper's simulation section: N unicycle
// robots on SE(2), each with a gyroscope and a wheel odometer (100 Hz), two
// UWB tags at known body-frame lever arms ranging all-to-all (50 Hz), GPS on
// some robots (10 Hz), and exchange slots (10 Hz), the times at which the
// distributed estimators' protocol runs the next exchange of its schedule
// (consensus/comm_graph.h); which robots exchange is not the simulator's
// business.
//
// Motion: robot r lives in its own square cell of a grid (side
// `cell_size_m`, robots in row-major order) and drives a smooth random
// twist, a forward speed and a turn rate that are sums of sinusoids with
// random frequencies and phases, plus a homing turn towards the cell centre
// that grows once the robot is more than `homing_start` of the cell's inner
// radius away. Robots stay inside their cells (tests check it), so no two
// collide. The truth is integrated exactly with the unicycle model's
// discretization, X_{k+1} = X_k Exp(dt [omega_k, v_k, s_k]), where the
// lateral slip s_k ~ N(0, lateral_std^2) is the unicycle's lateral input
// error: the estimators' process model (filters/unicycle.h) describes the
// data exactly.
//
// Measurements (time stamps on the odometry grid, t_k = k / odometry_rate):
//   odometry at t_{k+1}: [omega_k, v_k] - w, w ~ N(0, diag(gyro_std^2, speed_std^2)),
//                        the input held over (t_k, t_{k+1}];
//   range:  |(r_i + C_i l_a) - (r_j + C_j l_b)| + n, n ~ N(0, range_std^2), for
//           the (initiator i, tag a, responder j, tag b) that `range_pattern`
//           ranges at the epoch (the model of factors::InterRobotRange<SE2>);
//   GPS:    r + n, n ~ N(0, gps_std^2 I) (factors::GlobalPosition<SE2>).
// The paper says only "all-to-all UWB-range measurements at 50 Hz"; what a
// ranging epoch contains is `range_pattern`:
//   kAllPairs:        every robot pair i < j, every tag pair (a, b): 4 N (N - 1) / 2
//                     ranges per epoch, the initiator the lower id;
//   kTagPairInTurn:   every robot pair i < j, one tag pair, (a, b) cycling
//                     through (0,0), (0,1), (1,0), (1,1) with the epoch;
//   kInitiatorInTurn: one initiator per epoch, robot (epoch mod N) + 1, ranging
//                     every other robot in id order with every tag pair (a
//                     TDMA schedule: each robot takes part in about 8 ranges
//                     per epoch whatever N, each robot pair is ranged twice
//                     every N epochs).
// Each range is heard by both robots of the pair unless `ranges_initiator_only`
// (then only by robot i, the initiator).
//
// The initial belief is the same for every robot and estimator (the paper's
// assumption): X_hat_0 = X_0 Exp(-e), e ~ N(0, P_0) per robot, so that the
// error X_0 (-) X_hat_0 = e has the covariance P_0 = diag(initial_heading_std^2,
// initial_position_std^2 I).
//
// Events come out of one list, sorted by time and, at equal times, odometry
// first (it brings the state to t), then ranges, then GPS, then the
// exchange slot, each in robot order: every estimator sees the same
// data in the same order. A trial's data depend only on (seed, trial): the
// generator is seeded with std::seed_seq{seed, trial}.
//
// Contract: Simulate throws std::invalid_argument naming the field if the
// configuration is invalid (a rate that does not divide the odometry rate,
// a negative standard deviation, a GPS robot outside 1..N, ...).
#ifndef DCLIPSE_DATASETS_SIM2D_H_
#define DCLIPSE_DATASETS_SIM2D_H_

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "lie/se2.h"

namespace dclipse::datasets {

// What one ranging epoch contains (see the file comment).
enum class RangePattern { kAllPairs, kTagPairInTurn, kInitiatorInTurn };

// "all_pairs", "tag_pair_in_turn", "initiator_in_turn"; Parse throws
// std::invalid_argument naming the accepted names.
std::string ToString(RangePattern pattern);
RangePattern ParseRangePattern(const std::string& name);

struct Sim2dConfig {
  int num_robots = 3;
  double duration_s = 30.0;
  double odometry_rate_hz = 100.0;
  double range_rate_hz = 50.0;
  double gps_rate_hz = 10.0;
  double comm_rate_hz = 10.0;
  std::vector<int> gps_robots = {1};  // ids 1..N
  // The scenario's communication graph, in schedule order, for the
  // distributed estimators (consensus::CommGraph checks it); the simulator
  // does not use it.
  std::vector<std::pair<int, int>> edges = {{1, 2}, {1, 3}};
  bool ranges_initiator_only = false;
  RangePattern range_pattern = RangePattern::kAllPairs;
  std::array<Eigen::Vector2d, 2> tag_lever_arms = {Eigen::Vector2d(0.25, 0.15),
                                                   Eigen::Vector2d(-0.25, -0.15)};

  // Sensor noise (standard deviations per sample).
  double gyro_std = 0.01;      // rad/s
  double speed_std = 0.01;     // m/s
  double lateral_std = 0.005;  // m/s, true side slip
  double range_std = 0.05;     // m
  double gps_std = 0.02;       // m per axis

  // Initial uncertainty of every robot's pose (the shared initial belief).
  double initial_heading_std = 0.01;   // rad
  double initial_position_std = 0.02;  // m

  // Motion.
  double cell_size_m = 12.0;
  double mean_speed_mps = 1.0;
  double speed_variation = 0.3;      // relative amplitude of the speed's sinusoid
  double turn_rate_amplitude = 0.6;  // rad/s
  double homing_start = 0.4;         // fraction of the cell's inner radius
  double max_turn_rate = 2.0;        // rad/s
};

// Robot `robot`'s gyro and wheel odometry [omega, v], held over (t - dt, t].
struct Odometry {
  int robot = 0;
  Eigen::Vector2d input = Eigen::Vector2d::Zero();
  double dt = 0.0;
};

// Range between tag `tag_a` of robot_i and tag `tag_b` of robot_j.
struct RangeMeasurement {
  int robot_i = 0;
  int tag_a = 0;
  int robot_j = 0;
  int tag_b = 0;
  double range = 0.0;
  double variance = 0.0;
  bool heard_by_j = true;  // robot_i always has it
};

struct GpsMeasurement {
  int robot = 0;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();
};

// The k-th exchange slot of the trial (k = 0, 1, ..., at comm_rate_hz).
struct ExchangeSlot {
  long index = 0;
};

struct Event {
  double time = 0.0;
  std::variant<Odometry, RangeMeasurement, GpsMeasurement, ExchangeSlot> data;
};

struct Sim2dTrial {
  Sim2dConfig config;
  std::vector<Event> events;  // time-ordered, see the file comment
  // truth[r - 1][k]: robot r's pose at t_k = k * truth_dt, k = 0..num_steps.
  std::vector<std::vector<lie::SE2::Element>> truth;
  double truth_dt = 0.0;
  std::vector<lie::SE2::Element> initial_mean;  // per robot, index r - 1
  Eigen::Matrix3d initial_covariance = Eigen::Matrix3d::Identity();

  int num_steps() const { return static_cast<int>(truth.front().size()) - 1; }
  // Truth of robot r at a time on the odometry grid; throws
  // std::out_of_range if the time is outside [0, duration] or off the grid.
  const lie::SE2::Element& Truth(int robot, double t) const;
};

// Throws std::invalid_argument naming the field if the configuration is
// invalid.
void Validate(const Sim2dConfig& config);

Sim2dTrial Simulate(const Sim2dConfig& config, std::uint64_t seed, int trial);

// The paper's scenarios with the default noise: "S1" (robot 1 has GPS, star
// graph, any N >= 2) and "S2" (N = 4, GPS on 1 and 4, edges (1,2), (1,3),
// (1,4), (2,4), (3,4)). Throws std::invalid_argument naming the scenario or
// N if they do not fit.
Sim2dConfig Scenario(const std::string& name, int num_robots);

}  // namespace dclipse::datasets

#endif  // DCLIPSE_DATASETS_SIM2D_H_
