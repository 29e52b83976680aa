#include "datasets/sim3d.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "factors/relative_motion.h"
#include "lie/matrix_checks.h"
#include "lie/so3.h"

namespace dclipse::datasets {
namespace {

constexpr double kPi = 3.14159265358979323846;
// The reference's two sinusoids per axis, weighted so that they sum to at
// most the amplitude.
constexpr double kWeights[2] = {0.6, 0.4};
// Frequency ranges of the reference sinusoids, Hz (before the time scaling
// that bounds the speed and the yaw rate).
constexpr double kHorizontalFrequency[2] = {0.05, 0.25};
constexpr double kVerticalFrequency[2] = {0.03, 0.12};
constexpr double kYawFrequency[2] = {0.02, 0.1};
// Gains of the tracking term of a_cmd, 1/s^2 and 1/s (a critically damped
// pair at 2 rad/s; it only corrects the discretization's drift, ~1e-6 m).
constexpr double kPositionGain = 4.0;
constexpr double kVelocityGain = 4.0;

using Input = filters::ImuModel::Input;

// ---------------------------------------------------------------------------
// Configuration checks.

std::string Field(const std::string& name, double value) {
  return "Sim3dConfig." + name + " = " + std::to_string(value);
}

[[noreturn]] void Reject(const std::string& name, const std::string& why) {
  throw std::invalid_argument("Sim3dConfig." + name + ": " + why);
}

void RequireNonNegative(const std::string& name, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    throw std::invalid_argument(Field(name, value) + ": must be finite and >= 0");
  }
}

void RequirePositive(const std::string& name, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(Field(name, value) + ": must be finite and > 0");
  }
}

void RequireRate(const Sim3dConfig& config, const std::string& name, double rate) {
  RequirePositive(name, rate);
  if (rate > config.imu_rate_hz) {
    throw std::invalid_argument(Field(name, rate) + ": must not exceed imu_rate_hz = " +
                                std::to_string(config.imu_rate_hz));
  }
}

void RequireRobot(const Sim3dConfig& config, const std::string& name, int robot) {
  if (robot < 1 || robot > config.num_robots) {
    Reject(name, "robot " + std::to_string(robot) + " is outside 1.." +
                     std::to_string(config.num_robots));
  }
}

void ValidateTeam(const Sim3dConfig& config) {
  if (config.num_robots < 1) Reject("num_robots", "must be >= 1");
  std::set<int> anchor_robots;
  for (int r : config.anchor_robots) {
    RequireRobot(config, "anchor_robots", r);
    if (!anchor_robots.insert(r).second) {
      Reject("anchor_robots", "robot " + std::to_string(r) + " twice");
    }
  }
  std::set<std::pair<int, int>> pairs;
  for (const auto& [i, j] : config.ranging_pairs) {
    RequireRobot(config, "ranging_pairs", i);
    RequireRobot(config, "ranging_pairs", j);
    const std::string pair = "(" + std::to_string(i) + ", " + std::to_string(j) + ")";
    if (i == j) Reject("ranging_pairs", pair + " ranges a robot to itself");
    if (!pairs.insert(std::minmax(i, j)).second) Reject("ranging_pairs", pair + " twice");
  }
  for (const Eigen::Vector3d& anchor : config.anchors) {
    if (!lie::AllFinite(anchor)) Reject("anchors", "an anchor position is not finite");
  }
  const size_t n = static_cast<size_t>(config.num_robots);
  if (config.tag_lever_arms.size() != n) Reject("tag_lever_arms", "needs one pair per robot");
  for (const auto& arms : config.tag_lever_arms) {
    if (!lie::AllFinite(arms[0]) || !lie::AllFinite(arms[1]))
      Reject("tag_lever_arms", "not finite");
  }
  if (config.altimeter_biases.size() != n) Reject("altimeter_biases", "needs one per robot");
  for (double bias : config.altimeter_biases) {
    if (!std::isfinite(bias)) Reject("altimeter_biases", "not finite");
  }
}

void ValidateRangeNoise(const std::string& name, const UwbRangeNoise& noise) {
  RequireNonNegative(name + ".core_std", noise.core_std);
  RequireNonNegative(name + ".outlier_min_m", noise.outlier_min_m);
  RequireNonNegative(name + ".outlier_mean_excess_m", noise.outlier_mean_excess_m);
  if (!(noise.outlier_fraction >= 0.0 && noise.outlier_fraction <= 1.0)) {
    throw std::invalid_argument(Field(name + ".outlier_fraction", noise.outlier_fraction) +
                                ": must be in [0, 1]");
  }
}

void ValidateNoise(const Sim3dConfig& config) {
  const std::pair<const char*, double> standard_deviations[] = {
      {"imu_noise.gyro_density", config.imu_noise.gyro_density},
      {"imu_noise.accel_density", config.imu_noise.accel_density},
      {"imu_noise.gyro_bias_walk", config.imu_noise.gyro_bias_walk},
      {"imu_noise.accel_bias_walk", config.imu_noise.accel_bias_walk},
      {"gyro_bias_std", config.gyro_bias_std},
      {"accel_bias_std", config.accel_bias_std},
      {"altimeter_std", config.altimeter_std},
      {"initial_attitude_std", config.initial_attitude_std},
      {"initial_velocity_std", config.initial_velocity_std},
      {"initial_position_std", config.initial_position_std},
      {"initial_gyro_bias_std", config.initial_gyro_bias_std},
      {"initial_accel_bias_std", config.initial_accel_bias_std}};
  for (const auto& [name, value] : standard_deviations) RequireNonNegative(name, value);
  ValidateRangeNoise("anchor_range_noise", config.anchor_range_noise);
  ValidateRangeNoise("inter_robot_range_noise", config.inter_robot_range_noise);
}

// ---------------------------------------------------------------------------
// Motion.

// A robot's cell: its centre and the half extents of the box its reference
// stays in.
struct Cell {
  Eigen::Vector3d centre;
  Eigen::Vector3d half_extent;
};

Cell CellOf(const Sim3dConfig& config, int index) {
  const int columns = static_cast<int>(std::ceil(std::sqrt(config.num_robots)));
  const int rows = (config.num_robots + columns - 1) / columns;
  const Eigen::Vector3d size = config.flight_volume_max - config.flight_volume_min;
  const Eigen::Vector3d cell_size(size.x() / columns, size.y() / rows, size.z());
  const Eigen::Vector3d position(index % columns + 0.5, index / columns + 0.5, 0.5);
  Cell cell;
  cell.centre = config.flight_volume_min + cell_size.cwiseProduct(position);
  cell.half_extent = 0.5 * cell_size - Eigen::Vector3d(config.cell_margin_m, config.cell_margin_m,
                                                       config.height_margin_m);
  return cell;
}

void ValidateMotion(const Sim3dConfig& config) {
  if (!lie::AllFinite(config.flight_volume_min) || !lie::AllFinite(config.flight_volume_max)) {
    Reject("flight_volume_min/max", "not finite");
  }
  RequireNonNegative("cell_margin_m", config.cell_margin_m);
  RequireNonNegative("height_margin_m", config.height_margin_m);
  const Eigen::Vector3d half = CellOf(config, 0).half_extent;
  if (!(half.x() > 0.0 && half.y() > 0.0)) {
    Reject("cell_margin_m", "leaves no room inside the cells of the flight volume for " +
                                std::to_string(config.num_robots) + " robots");
  }
  if (!(half.z() > 0.0)) Reject("height_margin_m", "leaves no room inside the flight volume");
  RequirePositive("max_speed_mps", config.max_speed_mps);
  RequireNonNegative("yaw_amplitude_rad", config.yaw_amplitude_rad);
  RequirePositive("max_yaw_rate", config.max_yaw_rate);
}

// a (0.6 sin(w_1 t + phi_1) + 0.4 sin(w_2 t + phi_2)) with its derivatives.
struct Oscillation {
  double amplitude = 0.0;
  double omega[2] = {0.0, 0.0};  // rad/s
  double phase[2] = {0.0, 0.0};

  Oscillation(double a, const double (&frequency_range)[2], std::mt19937_64& rng) : amplitude(a) {
    std::uniform_real_distribution<double> frequency(frequency_range[0], frequency_range[1]);
    std::uniform_real_distribution<double> angle(-kPi, kPi);
    for (int i = 0; i < 2; ++i) {
      omega[i] = 2.0 * kPi * frequency(rng);
      phase[i] = angle(rng);
    }
  }
  // The bound on |d/dt|.
  double RateBound() const { return amplitude * (kWeights[0] * omega[0] + kWeights[1] * omega[1]); }
  void ScaleTime(double s) {
    omega[0] *= s;
    omega[1] *= s;
  }
  // [value, d/dt, d^2/dt^2] at t.
  Eigen::Vector3d At(double t) const {
    Eigen::Vector3d out = Eigen::Vector3d::Zero();
    for (int i = 0; i < 2; ++i) {
      const double a = amplitude * kWeights[i];
      const double angle = omega[i] * t + phase[i];
      out += a * Eigen::Vector3d(std::sin(angle), omega[i] * std::cos(angle),
                                 -omega[i] * omega[i] * std::sin(angle));
    }
    return out;
  }
};

struct Reference {
  Eigen::Vector3d position;
  Eigen::Vector3d velocity;
  Eigen::Vector3d acceleration;
  double yaw = 0.0;
};

// One robot's reference flight in its cell (file comment of sim3d.h).
class ReferenceFlight {
 public:
  ReferenceFlight(const Sim3dConfig& config, const Cell& cell, std::mt19937_64& rng)
      : centre_(cell.centre),
        axes_{Oscillation(cell.half_extent.x(), kHorizontalFrequency, rng),
              Oscillation(cell.half_extent.y(), kHorizontalFrequency, rng),
              Oscillation(cell.half_extent.z(), kVerticalFrequency, rng)},
        yaw_(config.yaw_amplitude_rad, kYawFrequency, rng) {
    yaw_offset_ = std::uniform_real_distribution<double>(-kPi, kPi)(rng);
    const double speed_bound =
        Eigen::Vector3d(axes_[0].RateBound(), axes_[1].RateBound(), axes_[2].RateBound()).norm();
    if (speed_bound > config.max_speed_mps) {
      for (Oscillation& axis : axes_) axis.ScaleTime(config.max_speed_mps / speed_bound);
    }
    if (yaw_.RateBound() > config.max_yaw_rate) {
      yaw_.ScaleTime(config.max_yaw_rate / yaw_.RateBound());
    }
  }

  Reference At(double t) const {
    Reference ref;
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d d = axes_[a].At(t);
      ref.position(a) = centre_(a) + d(0);
      ref.velocity(a) = d(1);
      ref.acceleration(a) = d(2);
    }
    ref.yaw = yaw_offset_ + yaw_.At(t)(0);
    return ref;
  }

 private:
  Eigen::Vector3d centre_;
  Oscillation axes_[3];
  Oscillation yaw_;
  double yaw_offset_ = 0.0;
};

// A quadrotor's attitude for the acceleration and yaw: body z along the
// thrust a - g, body x in the vertical plane of the heading.
Eigen::Matrix3d QuadrotorAttitude(const Reference& ref, const Eigen::Vector3d& gravity) {
  const Eigen::Vector3d z = (ref.acceleration - gravity).normalized();
  const Eigen::Vector3d heading(std::cos(ref.yaw), std::sin(ref.yaw), 0.0);
  const Eigen::Vector3d y = z.cross(heading).normalized();
  Eigen::Matrix3d c;
  c << y.cross(z), y, z;
  return c;
}

// The true input over (t_k, t_{k+1}] from the true state (sim3d.h).
Input TrueInput(const filters::ImuState& x, const Reference& now, const Reference& next,
                const Eigen::Vector3d& gravity, double dt) {
  const Eigen::Matrix3d c = x.pose.topLeftCorner<3, 3>();
  const Eigen::Vector3d v = x.pose.block<3, 1>(0, 3);
  const Eigen::Vector3d r = x.pose.block<3, 1>(0, 4);
  const Eigen::Vector3d omega =
      lie::SO3::Log(c.transpose() * QuadrotorAttitude(next, gravity)) / dt;
  const Eigen::Vector3d a_cmd = (next.velocity - now.velocity) / dt +
                                kPositionGain * (now.position - r) +
                                kVelocityGain * (now.velocity - v);
  Input u;
  u.head<3>() = omega;
  u.tail<3>() = lie::SO3::JlInv(dt * omega) * (c.transpose() * (a_cmd - gravity));
  return u;
}

// ---------------------------------------------------------------------------
// Sampling.

// The IMU steps in [1, num_steps] nearest to (n + phase) / rate_hz, n >= 0.
std::vector<int> SampleSteps(double rate_hz, double phase, double imu_rate_hz, int num_steps) {
  std::vector<int> steps;
  for (long n = 0;; ++n) {
    const long step = std::lround((n + phase) * imu_rate_hz / rate_hz);
    if (step > num_steps) break;
    if (step >= 1) steps.push_back(static_cast<int>(step));
  }
  return steps;
}

// For each IMU step 0..num_steps, the streams s (ascending) of `num_streams`
// interleaved streams at rate_hz that sample at it (phase (s + 1/2) / S).
std::vector<std::vector<int>> InterleavedSchedule(int num_streams, double rate_hz,
                                                  double imu_rate_hz, int num_steps) {
  std::vector<std::vector<int>> at(static_cast<size_t>(num_steps) + 1);
  for (int s = 0; s < num_streams; ++s) {
    const double phase = (s + 0.5) / num_streams;
    for (int step : SampleSteps(rate_hz, phase, imu_rate_hz, num_steps)) at[step].push_back(s);
  }
  return at;
}

// A generator per purpose, so that the truth does not depend on the noise
// levels or rates, and one sensor's draws not on another's.
enum Purpose { kMotion = 0, kBias, kImuNoise, kRangeNoise, kAltimeterNoise, kBelief };

std::mt19937_64 Generator(std::uint64_t seed, int trial, Purpose purpose) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(trial), static_cast<std::uint32_t>(purpose)};
  return std::mt19937_64(seq);
}

// One trial's data, built in steps: the truth (motion, then biases), the
// events, the initial belief.
class TrialBuilder {
 public:
  TrialBuilder(const Sim3dConfig& config, std::uint64_t seed, int trial)
      : config_(config),
        model_(config.imu_noise, factors::DefaultGravity()),
        dt_(1.0 / config.imu_rate_hz),
        num_steps_(static_cast<int>(std::lround(config.duration_s * config.imu_rate_hz))),
        motion_rng_(Generator(seed, trial, kMotion)),
        bias_rng_(Generator(seed, trial, kBias)),
        imu_rng_(Generator(seed, trial, kImuNoise)),
        range_rng_(Generator(seed, trial, kRangeNoise)),
        altimeter_rng_(Generator(seed, trial, kAltimeterNoise)),
        belief_rng_(Generator(seed, trial, kBelief)) {
    out_.config = config;
    out_.truth_dt = dt_;
    out_.truth.resize(config.num_robots);
    out_.true_input.resize(config.num_robots);
  }

  Sim3dTrial Build() {
    for (int r = 0; r < config_.num_robots; ++r) Fly(r);
    for (int r = 0; r < config_.num_robots; ++r) WalkBiases(r);
    EmitEvents();
    DrawInitialBelief();
    return std::move(out_);
  }

 private:
  void Fly(int index) {
    const ReferenceFlight flight(config_, CellOf(config_, index), motion_rng_);
    const Eigen::Vector3d& g = model_.gravity();
    std::vector<filters::ImuState>& truth = out_.truth[index];
    std::vector<Input>& inputs = out_.true_input[index];
    truth.resize(static_cast<size_t>(num_steps_) + 1);
    inputs.resize(static_cast<size_t>(num_steps_));
    Reference now = flight.At(0.0);
    truth[0].pose.topLeftCorner<3, 3>() = QuadrotorAttitude(now, g);
    truth[0].pose.block<3, 1>(0, 3) = now.velocity;
    truth[0].pose.block<3, 1>(0, 4) = now.position;
    for (int k = 0; k < num_steps_; ++k) {
      const Reference next = flight.At((k + 1) * dt_);
      inputs[k] = TrueInput(truth[k], now, next, g, dt_);
      truth[k + 1].pose =
          model_.Predict(filters::ImuState{truth[k].pose, Input::Zero()}, inputs[k], dt_).pose;
      now = next;
    }
  }

  void WalkBiases(int index) {
    std::vector<filters::ImuState>& truth = out_.truth[index];
    const double walk[2] = {config_.imu_noise.gyro_bias_walk * std::sqrt(dt_),
                            config_.imu_noise.accel_bias_walk * std::sqrt(dt_)};
    const double turn_on[2] = {config_.gyro_bias_std, config_.accel_bias_std};
    for (int i = 0; i < 6; ++i) truth[0].bias(i) = turn_on[i / 3] * bias_normal_(bias_rng_);
    for (int k = 0; k < num_steps_; ++k) {
      for (int i = 0; i < 6; ++i) {
        truth[k + 1].bias(i) = truth[k].bias(i) + walk[i / 3] * bias_normal_(bias_rng_);
      }
    }
  }

  const filters::ImuState& TruthAt(int robot, int step) const {
    return out_.truth[robot - 1][static_cast<size_t>(step)];
  }

  Eigen::Vector3d TagPosition(int robot, int tag, int step) const {
    const lie::SE23::Element& pose = TruthAt(robot, step).pose;
    return pose.block<3, 1>(0, 4) +
           pose.topLeftCorner<3, 3>() * config_.tag_lever_arms[robot - 1][tag];
  }

  // u_k + b_k - w, the measurement held over (t_{step-1}, t_step].
  ImuSample MeasureImu(int robot, int step) {
    const double white[2] = {config_.imu_noise.gyro_density / std::sqrt(dt_),
                             config_.imu_noise.accel_density / std::sqrt(dt_)};
    Input w;
    for (int i = 0; i < 6; ++i) w(i) = white[i / 3] * imu_normal_(imu_rng_);
    const Input u = out_.true_input[robot - 1][step - 1] + TruthAt(robot, step - 1).bias - w;
    ImuSample sample;
    sample.robot = robot;
    sample.gyro = u.head<3>();
    sample.accel = u.tail<3>();
    sample.dt = dt_;
    return sample;
  }

  // The UWB error of sim3d.h; three draws whatever the outcome.
  double RangeError(const UwbRangeNoise& noise) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const double core = noise.core_std * range_normal_(range_rng_);
    const bool outlier = unit(range_rng_) < noise.outlier_fraction;
    const double excess = -noise.outlier_mean_excess_m * std::log1p(-unit(range_rng_));
    return outlier ? noise.outlier_min_m + excess : core;
  }

  // The stream's range (robot, tag, anchor set) at the step.
  AnchorRange MeasureAnchorRange(AnchorRange range, int step) {
    const UwbRangeNoise& noise = config_.anchor_range_noise;
    range.variance = noise.core_std * noise.core_std;
    range.range =
        (TagPosition(range.robot, range.tag, step) - config_.anchors[range.anchor]).norm() +
        RangeError(noise);
    return range;
  }

  // The stream's range (robots and tags set) at the step.
  RangeMeasurement MeasureInterRobotRange(RangeMeasurement range, int step) {
    const UwbRangeNoise& noise = config_.inter_robot_range_noise;
    range.variance = noise.core_std * noise.core_std;
    range.heard_by_j = !config_.ranges_initiator_only;
    const Eigen::Vector3d d = TagPosition(range.robot_i, range.tag_a, step) -
                              TagPosition(range.robot_j, range.tag_b, step);
    range.range = d.norm() + RangeError(noise);
    return range;
  }

  AltimeterReading MeasureAltitude(int robot, int step) {
    AltimeterReading reading;
    reading.robot = robot;
    reading.variance = config_.altimeter_std * config_.altimeter_std;
    reading.height = TruthAt(robot, step).pose(2, 4) + config_.altimeter_biases[robot - 1] +
                     config_.altimeter_std * altimeter_normal_(altimeter_rng_);
    return reading;
  }

  void EmitEvents();
  void DrawInitialBelief();

  const Sim3dConfig& config_;
  const filters::ImuModel model_;
  const double dt_;
  const int num_steps_;
  std::mt19937_64 motion_rng_, bias_rng_, imu_rng_, range_rng_, altimeter_rng_, belief_rng_;
  // One standard normal per generator: std::normal_distribution caches the
  // second value of each pair it draws, so sharing one would mix streams.
  std::normal_distribution<double> bias_normal_, imu_normal_, range_normal_, altimeter_normal_,
      belief_normal_;
  Sim3dTrial out_;
};

void TrialBuilder::EmitEvents() {
  std::vector<int> anchor_robots = config_.anchor_robots;
  std::sort(anchor_robots.begin(), anchor_robots.end());
  // One stream per (robot, tag, anchor) and per (pair, tag, tag): its
  // measurement without the range.
  std::vector<AnchorRange> anchor_streams;
  for (int r : anchor_robots) {
    for (int tag = 0; tag < 2; ++tag) {
      for (int m = 0; m < static_cast<int>(config_.anchors.size()); ++m) {
        anchor_streams.push_back(AnchorRange{r, tag, m, 0.0, 0.0});
      }
    }
  }
  std::vector<RangeMeasurement> pair_streams;
  for (const auto& [i, j] : config_.ranging_pairs) {
    for (int a = 0; a < 2; ++a) {
      for (int b = 0; b < 2; ++b)
        pair_streams.push_back(RangeMeasurement{i, a, j, b, 0.0, 0.0, true});
    }
  }
  const double imu_rate = config_.imu_rate_hz;
  const auto anchor_at = InterleavedSchedule(static_cast<int>(anchor_streams.size()),
                                             config_.anchor_range_rate_hz, imu_rate, num_steps_);
  std::vector<bool> is_epoch(static_cast<size_t>(num_steps_) + 1, false);
  for (int step : SampleSteps(config_.inter_robot_range_rate_hz, 1.0, imu_rate, num_steps_)) {
    is_epoch[step] = true;
  }
  const auto altimeter_at =
      InterleavedSchedule(config_.num_robots, config_.altimeter_rate_hz, imu_rate, num_steps_);
  const std::vector<int> slots = SampleSteps(config_.comm_rate_hz, 1.0, imu_rate, num_steps_);
  size_t next_slot = 0;
  for (int step = 1; step <= num_steps_; ++step) {
    const double t = step / imu_rate;
    for (int r = 1; r <= config_.num_robots; ++r) out_.events.push_back({t, MeasureImu(r, step)});
    for (int s : anchor_at[step]) {
      out_.events.push_back({t, MeasureAnchorRange(anchor_streams[s], step)});
    }
    if (is_epoch[step]) {
      for (const RangeMeasurement& stream : pair_streams) {
        out_.events.push_back({t, MeasureInterRobotRange(stream, step)});
      }
    }
    for (int s : altimeter_at[step]) out_.events.push_back({t, MeasureAltitude(s + 1, step)});
    if (next_slot < slots.size() && slots[next_slot] == step) {
      out_.events.push_back({t, ExchangeSlot{static_cast<long>(next_slot)}});
      ++next_slot;
    }
  }
}

void TrialBuilder::DrawInitialBelief() {
  const Eigen::Matrix<double, 15, 1> std_dev = InitialStdDev(
      config_.initial_attitude_std, config_.initial_velocity_std, config_.initial_position_std,
      config_.initial_gyro_bias_std, config_.initial_accel_bias_std);
  out_.initial_covariance = std_dev.array().square().matrix().asDiagonal();
  for (int r = 0; r < config_.num_robots; ++r) {
    Eigen::Matrix<double, 15, 1> e;
    for (int i = 0; i < 15; ++i) e(i) = std_dev(i) * belief_normal_(belief_rng_);
    const filters::ImuState& x0 = out_.truth[r].front();
    filters::ImuState mean;
    mean.pose = x0.pose * lie::SE23::Exp(-e.head<9>());
    mean.bias = x0.bias - e.tail<6>();
    out_.initial_mean.push_back(mean);
  }
}

}  // namespace

filters::ImuModel::Input ImuSample::input() const {
  filters::ImuModel::Input u;
  u << gyro, accel;
  return u;
}

Eigen::Matrix<double, 15, 1> InitialStdDev(double attitude_std, double velocity_std,
                                           double position_std, double gyro_bias_std,
                                           double accel_bias_std) {
  Eigen::Matrix<double, 15, 1> std_dev;
  std_dev << Eigen::Vector3d::Constant(attitude_std), Eigen::Vector3d::Constant(velocity_std),
      Eigen::Vector3d::Constant(position_std), Eigen::Vector3d::Constant(gyro_bias_std),
      Eigen::Vector3d::Constant(accel_bias_std);
  return std_dev;
}

void Validate(const Sim3dConfig& config) {
  RequirePositive("duration_s", config.duration_s);
  RequirePositive("imu_rate_hz", config.imu_rate_hz);
  RequireRate(config, "anchor_range_rate_hz", config.anchor_range_rate_hz);
  RequireRate(config, "inter_robot_range_rate_hz", config.inter_robot_range_rate_hz);
  RequireRate(config, "altimeter_rate_hz", config.altimeter_rate_hz);
  RequireRate(config, "comm_rate_hz", config.comm_rate_hz);
  ValidateTeam(config);
  ValidateNoise(config);
  ValidateMotion(config);
}

int Sim3dTrial::StepAt(double t) const {
  const double k = std::round(t / truth_dt);
  if (!(std::abs(k * truth_dt - t) <= 1e-9 && k >= 0 && k <= num_steps())) {
    throw std::out_of_range("Sim3dTrial: t = " + std::to_string(t) +
                            " is not on the IMU grid [0, " +
                            std::to_string(num_steps() * truth_dt) + "] s");
  }
  return static_cast<int>(k);
}

const filters::ImuState& Sim3dTrial::Truth(int robot, double t) const {
  if (robot < 1 || robot > static_cast<int>(truth.size())) {
    throw std::out_of_range("Sim3dTrial::Truth: no robot " + std::to_string(robot));
  }
  return truth[robot - 1][static_cast<size_t>(StepAt(t))];
}

Sim3dTrial Simulate(const Sim3dConfig& config, std::uint64_t seed, int trial) {
  Validate(config);
  return TrialBuilder(config, seed, trial).Build();
}

Sim3dConfig Scenario3d(const std::string& name, double comm_rate_hz) {
  if (name != "miluv_0b") {
    throw std::invalid_argument("unknown 3D scenario '" + name + "' (expected miluv_0b)");
  }
  Sim3dConfig config;  // the defaults are the paper's experiment
  config.comm_rate_hz = comm_rate_hz;
  Validate(config);
  return config;
}

}  // namespace dclipse::datasets
