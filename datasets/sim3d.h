// The 3D multi-robot simulator of the paper's experiment (the MILUV team):
// N quadrotors on SE_2(3) with IMU biases, state (T in SE_2(3), b = [b_g; b_a]
// in R^6) as in filters/imu.h, each with a 200 Hz IMU, two UWB tags ranging to
// six anchors (some robots) and to other robots' tags, and an altimeter, plus
// exchange slots, the times at which the distributed estimators' protocol runs
// the next exchange of its schedule (consensus/comm_graph.h).
//
// Motion. Robot r flies in its own cell of a grid over the flight volume
// (ceil(sqrt N) columns along x, robots in row-major order), at least
// `cell_margin_m` inside the cell's walls and `height_margin_m` inside the
// volume's floor and ceiling, so no two robots come closer than
// 2 cell_margin_m. Its reference is a sum of two sinusoids per axis about the
// cell centre c, p_ref(t) = c + h (.) (0.6 sin(2 pi f_1 t + phi_1) + 0.4 sin(2 pi
// f_2 t + phi_2)), h the cell's inner half extents, with random frequencies
// and phases, scaled in time so that the bound on |dp_ref/dt| is at most
// `max_speed_mps`; the yaw reference psi_ref(t) is built the same way
// (amplitude `yaw_amplitude_rad`, rate bound `max_yaw_rate`). The attitude is
// a quadrotor's: body z along the thrust a_ref - g, then the yaw psi_ref.
// The true inputs are computed in closed loop from the true state T_k at
// t_k = k dt (dt = 1 / imu_rate_hz):
//   omega_k = Log(C_k^T C_ref(t_{k+1})) / dt                (attitude reached at t_{k+1}),
//   a_k     = Jl(dt omega_k)^-1 C_k^T (a_cmd - g),
//   a_cmd   = (v_ref(t_{k+1}) - v_ref(t_k)) / dt + 4 (r_ref - r_k) + 4 (v_ref - v_k),
// and the truth is integrated with the estimators' own discretization,
//   T_{k+1} = filters::ImuModel::Predict((T_k, 0), u_k = [omega_k; a_k], dt),
// so that propagating the true state with the true inputs reproduces it
// exactly. The biases are a random walk from a turn-on draw,
//   b_0 ~ N(0, diag(gyro_bias_std^2 I, accel_bias_std^2 I)),
//   b_{k+1} = b_k + w_b,   w_b ~ N(0, diag(s_bg^2 dt I, s_ba^2 dt I)),
// with ImuModel's conventions (filters/imu.h): densities s_g, s_a, random
// walks s_bg, s_ba, gravity g = factors::DefaultGravity() along -z.
//
// Measurements (time stamps on the IMU grid):
//   IMU at t_{k+1}: u = u_k + b_k - w, w ~ N(0, diag(s_g^2 / dt I, s_a^2 / dt I)),
//                   the input held over (t_k, t_{k+1}] (u - b_k + w = u_k);
//   anchor range:   |r + C l_a - p_m| + e (factors::RangeToAnchor<SE23>), tag a's
//                   lever arm l_a, anchor m at p_m, for the `anchor_robots`;
//   inter-robot:    |(r_i + C_i l_a) - (r_j + C_j l_b)| + e
//                   (factors::InterRobotRange<SE23>) for every tag pair (a, b)
//                   of the `ranging_pairs` (i, j), robot i the initiator;
//   altimeter:      z + beta_r + n, n ~ N(0, altimeter_std^2), beta_r the robot's
//                   known bias (factors::Altitude<SE23>).
// Each range is heard by both robots of the pair unless
// `ranges_initiator_only` (then by robot i only). Tag a of robot k is MILUV
// tag 10 k + a; anchor m is anchor m of the constellation.
//
// UWB range error e (one UwbRangeNoise per kind, anchor and inter-robot):
//   e = core_std n,            n ~ N(0, 1),                  with probability 1 - p,
//   e = outlier_min_m + x,     x ~ Exp(mean outlier_mean_excess_m), with probability p,
// and the reported variance is core_std^2: the estimators assume the Gaussian
// core and rely on their NIS gate for the outliers. The defaults (both kinds)
// are fitted to the real inter-robot errors of MILUV's
// samples/uwb_range_30s.csv (30.5 s of three flying quadrotors; python3 over
// its rows): the 1052 rows whose ids are both tags have e = range - gt_range
// with std 0.180 m, 3.2% of |e| above 0.5 m (34 rows, every one positive:
// late first paths), a std of 0.113 m for the rows with |e| <= 0.5 m (their
// mean, -0.014 m, is not simulated) and excesses over 0.5 m of mean 0.24 m
// (std 0.26 m, as an exponential's); the model's std is then 0.178 m. The
// file's 1547 anchor rows, against constellation "0" (the one it was recorded
// with) from the motion-capture poses and the tags' lever arms, are worse:
// std 0.239 m, 8.9% above 0.5 m (all positive), core std 0.117 m, mean excess
// 0.24 m, i.e. anchor_range_noise = {0.117, 0.089, 0.5, 0.24}. (With those, a
// single-robot EKF with a 99% gate loses lock in about 1% of 30 s trials: an
// early outlier that passes the gate, then good ranges gated; with the
// defaults in about 0.3%.) Rates from the same file: each (tag, anchor) pair
// 1.41 Hz (1547 rows over 36 pairs), each inter-robot tag pair 2.87 Hz (1052
// rows over 12 pairs, 11.5 ranges per second per robot pair); the simulated
// inter-robot ranges come in epochs of 4 Hz (16 ranges per second per pair,
// see Sampling). The altimeter's rate and noise are assumptions (no
// height data in the sample); its biases are MILUV's config/height/bias.yaml.
//
// Sampling: a sensor stream at rate f (one per (robot, tag, anchor), per
// robot for the altimeter) takes its n-th sample at the IMU step nearest to
// (n + (s + 1/2) / S) / f, s = 0..S-1 its index among the S streams of its
// kind, so that the streams interleave as UWB's time slots do. Inter-robot
// ranges come in ranging epochs instead: every tag pair of every ranging pair
// at the IMU step nearest to (n + 1) / f. At an inter-robot measurement every
// robot broadcasts its RMI (consensus/protocol.h), so at an epoch every
// robot's belief of every neighbour is current: the epochs are the times at
// which the distributed estimates can be evaluated (a rate that divides
// imu_rate_hz puts them on a regular grid). Exchange slot k is at the IMU step nearest to (k + 1) /
// comm_rate_hz (a rate need not divide imu_rate_hz; the slots of 3 Hz are 0.335, 0.665, 1.0, ...
// s).
//
// The initial belief is the same for every robot and estimator:
// X_hat_0 = X_0 (+) (-e), e ~ N(0, P_0) per robot over [phi; v; r; b_g; b_a]
// (T_hat_0 = T_0 Exp(-e_T), b_hat_0 = b_0 - e_b), so that the error
// X_0 (-) X_hat_0 = e has the covariance P_0 = diag(initial_*_std^2).
//
// Events come out of one list, sorted by time and, at equal times, IMU
// samples first (they bring the state to t), then anchor ranges,
// inter-robot ranges, altimeter readings and the exchange slot, each kind
// in stream order: every estimator sees the same data in the same order. A
// trial's data depend only on (seed, trial): its generators are seeded with
// std::seed_seq{seed, trial, purpose}, one per purpose (motion, biases, IMU
// noise, ranges, altimeter, belief), so that changing one sensor does not
// change the truth or another sensor's draws.
//
// Contract: Validate (and Simulate, which calls it) throws
// std::invalid_argument naming the field if the configuration is invalid (a
// rate above imu_rate_hz, a negative standard deviation, a robot outside
// 1..N, a per-robot list of another length, a flight volume too small for
// the cells, ...). Truth throws std::out_of_range off the IMU grid.
#ifndef DCLIPSE_DATASETS_SIM3D_H_
#define DCLIPSE_DATASETS_SIM3D_H_

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "datasets/sim2d.h"  // RangeMeasurement, ExchangeSlot
#include "filters/imu.h"
#include "lie/sek3.h"

namespace dclipse::datasets {

// The UWB range error model of the file comment.
struct UwbRangeNoise {
  double core_std = 0.0;               // m
  double outlier_fraction = 0.0;       // p in [0, 1]
  double outlier_min_m = 0.5;          // m
  double outlier_mean_excess_m = 0.0;  // m
};

struct Sim3dConfig {
  int num_robots = 3;
  double duration_s = 30.0;
  double imu_rate_hz = 200.0;              // MILUV px4_imu.yaml update_rate
  double anchor_range_rate_hz = 1.41;      // per (tag, anchor) pair
  double inter_robot_range_rate_hz = 4.0;  // ranging epochs (every tag pair of every pair)
  double altimeter_rate_hz = 10.0;
  double comm_rate_hz = 3.0;
  // The communication graph, in schedule order, for the distributed
  // estimators (consensus::CommGraph checks it); the simulator does not use it.
  std::vector<std::pair<int, int>> edges = {{1, 2}, {1, 3}};
  std::vector<int> anchor_robots = {2, 3};                            // ids 1..N
  std::vector<std::pair<int, int>> ranging_pairs = {{1, 2}, {1, 3}};  // (initiator, responder)
  bool ranges_initiator_only = false;

  // MILUV config/uwb/anchors.yaml, constellation "0b", anchors 0..5 (m).
  std::vector<Eigen::Vector3d> anchors = {
      {3.3439013671875, 3.416623779296875, 1.802190673828125},
      {3.196878662109375, 0.2316029510498047, 1.584447998046875},
      {2.7928486328125, -2.947243896484375, 1.8933204345703125},
      {-2.55654833984375, -3.425950927734375, 1.7759444580078125},
      {-2.927654541015625, 0.693321533203125, 1.649156494140625},
      {-2.665625, 3.715351318359375, 1.892467529296875}};
  // Per robot r (index r - 1), its tags' body-frame lever arms (m): MILUV
  // config/uwb/tags.yaml, robot k = ifo00k, tags 10 k and 10 k + 1.
  std::vector<std::array<Eigen::Vector3d, 2>> tag_lever_arms = {
      {{{0.13189, -0.17245, -0.05249}, {-0.17542, 0.15712, -0.05307}}},
      {{{0.16544, -0.15085, -0.03456}, {-0.15467, 0.16972, -0.01680}}},
      {{{0.16685, -0.18113, -0.05576}, {-0.13485, 0.15468, -0.05164}}}};
  // Per robot, the altimeter's known bias beta_r (m): MILUV
  // config/height/bias.yaml.
  std::vector<double> altimeter_biases = {-0.0924, -0.0088, -0.1207};

  // MILUV config/imu/ifo001/px4_imu.yaml: gyroscope_noise_density,
  // accelerometer_noise_density, gyroscope_random_walk,
  // accelerometer_random_walk.
  filters::ImuNoise imu_noise = {0.0005456081828071378, 0.002397367389767996, 3.625839834648232e-05,
                                 0.00023355513441952419};
  double gyro_bias_std = 0.005;  // rad/s, the true turn-on bias
  double accel_bias_std = 0.05;  // m/s^2

  // Fitted to MILUV's real inter-robot ranges (file comment).
  UwbRangeNoise anchor_range_noise = {0.113, 0.032, 0.5, 0.24};
  UwbRangeNoise inter_robot_range_noise = {0.113, 0.032, 0.5, 0.24};
  double altimeter_std = 0.05;  // m

  // P_0, the initial uncertainty of every robot's state (shared belief).
  double initial_attitude_std = 0.02;    // rad
  double initial_velocity_std = 0.05;    // m/s
  double initial_position_std = 0.05;    // m
  double initial_gyro_bias_std = 0.005;  // rad/s
  double initial_accel_bias_std = 0.05;  // m/s^2

  // Motion: the flight volume is the anchors' span inset by 0.5 m
  // horizontally, heights 0.5 to 2 m.
  Eigen::Vector3d flight_volume_min = Eigen::Vector3d(-2.5, -2.9, 0.5);
  Eigen::Vector3d flight_volume_max = Eigen::Vector3d(2.8, 3.2, 2.0);
  double cell_margin_m = 0.4;    // kept from the cell's walls
  double height_margin_m = 0.1;  // kept from the floor and ceiling of the volume
  double max_speed_mps = 1.5;
  double yaw_amplitude_rad = 1.5;
  double max_yaw_rate = 0.6;  // rad/s
};

// Robot `robot`'s IMU sample, held over (t - dt, t].
struct ImuSample {
  int robot = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // rad/s
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // m/s^2, specific force
  double dt = 0.0;

  // [gyro; accel], filters::ImuModel's input.
  filters::ImuModel::Input input() const;
};

// Range from tag `tag` of robot `robot` to anchor `anchor`.
struct AnchorRange {
  int robot = 0;
  int tag = 0;
  int anchor = 0;
  double range = 0.0;
  double variance = 0.0;
};

// The altimeter's reading z + beta_r + n.
struct AltimeterReading {
  int robot = 0;
  double height = 0.0;
  double variance = 0.0;
};

struct Sim3dEvent {
  double time = 0.0;
  // Inter-robot ranges are sim2d.h's RangeMeasurement (robot_i the
  // initiator), as are the exchange slots.
  std::variant<ImuSample, AnchorRange, RangeMeasurement, AltimeterReading, ExchangeSlot> data;
};

struct Sim3dTrial {
  Sim3dConfig config;
  std::vector<Sim3dEvent> events;  // time-ordered, see the file comment
  // truth[r - 1][k]: robot r's pose and biases at t_k = k * truth_dt,
  // k = 0..num_steps.
  std::vector<std::vector<filters::ImuState>> truth;
  // true_input[r - 1][k]: the bias- and noise-free [omega; a] held over
  // (t_k, t_{k+1}], k = 0..num_steps - 1.
  std::vector<std::vector<filters::ImuModel::Input>> true_input;
  double truth_dt = 0.0;
  std::vector<filters::ImuState> initial_mean;  // per robot, index r - 1
  Eigen::Matrix<double, 15, 15> initial_covariance = Eigen::Matrix<double, 15, 15>::Identity();

  int num_steps() const { return static_cast<int>(truth.front().size()) - 1; }
  // The IMU step k of a time t = k * truth_dt (to 1e-9 s); throws
  // std::out_of_range if t is outside [0, duration] or off the grid.
  int StepAt(double t) const;
  // Truth of robot r at a time on the IMU grid; throws std::out_of_range if
  // the robot does not exist or StepAt does.
  const filters::ImuState& Truth(int robot, double t) const;
};

// Throws std::invalid_argument naming the field if the configuration is
// invalid.
void Validate(const Sim3dConfig& config);

// The standard deviations of a diagonal P_0 over [phi; v; r; b_g; b_a].
Eigen::Matrix<double, 15, 1> InitialStdDev(double attitude_std, double velocity_std,
                                           double position_std, double gyro_bias_std,
                                           double accel_bias_std);

Sim3dTrial Simulate(const Sim3dConfig& config, std::uint64_t seed, int trial);

// The paper's experiment with the default (MILUV) sensors: "miluv_0b", three
// robots, edges (1,2), (1,3); robots 2 and 3 range to the six anchors, robot 1
// only to the others; inter-robot ranges on the edges (the paper: "ranging
// and communication based on the communication graph"), heard by both;
// every robot has the altimeter; consensus at `comm_rate_hz` (the paper: 2 and
// 3 Hz). Throws std::invalid_argument naming the scenario or the rate if
// they do not fit.
Sim3dConfig Scenario3d(const std::string& name, double comm_rate_hz = 3.0);

}  // namespace dclipse::datasets

#endif  // DCLIPSE_DATASETS_SIM3D_H_
