#include "datasets/sim2d.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "lie/matrix_checks.h"

namespace dclipse::datasets {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Distance kept between a robot's motion disk and the edge of its cell, m.
constexpr double kCellMargin = 1.0;

std::string Field(const std::string& name, double value) {
  return "Sim2dConfig." + name + " = " + std::to_string(value);
}

void CheckNonNegative(const std::string& name, double value) {
  if (!std::isfinite(value) || value < 0.0) {
    throw std::invalid_argument(Field(name, value) + ": must be finite and >= 0");
  }
}

void CheckPositive(const std::string& name, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(Field(name, value) + ": must be finite and > 0");
  }
}

// The number of odometry steps between two samples of a sensor at `rate`.
int Divisor(const Sim2dConfig& config, const std::string& name, double rate) {
  CheckPositive(name, rate);
  const double ratio = config.odometry_rate_hz / rate;
  const double rounded = std::round(ratio);
  if (rounded < 1.0 || std::abs(ratio - rounded) > 1e-9 * ratio) {
    throw std::invalid_argument(Field(name, rate) + ": must divide odometry_rate_hz = " +
                                std::to_string(config.odometry_rate_hz));
  }
  return static_cast<int>(rounded);
}

double WrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// One robot's smooth random twist: sinusoids in speed and turn rate, and a
// homing turn towards its cell centre.
class Driver {
 public:
  Driver(const Sim2dConfig& config, const Eigen::Vector2d& centre, std::mt19937_64& rng)
      : config_(config), centre_(centre) {
    std::uniform_real_distribution<double> phase(-kPi, kPi);
    std::uniform_real_distribution<double> slow(0.05, 0.2);
    std::uniform_real_distribution<double> turn(0.05, 0.3);
    speed_frequency_ = slow(rng);
    speed_phase_ = phase(rng);
    turn_frequency_[0] = turn(rng);
    turn_frequency_[1] = turn(rng);
    turn_phase_[0] = phase(rng);
    turn_phase_[1] = phase(rng);
  }

  double InnerRadius() const { return 0.5 * config_.cell_size_m - kCellMargin; }

  // [omega, v] at time t in pose x.
  Eigen::Vector2d Twist(double t, const lie::SE2::Element& x) const {
    const double speed =
        config_.mean_speed_mps *
        (1.0 + config_.speed_variation * std::sin(2.0 * kPi * speed_frequency_ * t + speed_phase_));
    double omega = config_.turn_rate_amplitude *
                   (std::sin(2.0 * kPi * turn_frequency_[0] * t + turn_phase_[0]) +
                    0.5 * std::sin(2.0 * kPi * turn_frequency_[1] * t + turn_phase_[1]));
    const Eigen::Vector2d to_centre = centre_ - x.block<2, 1>(0, 2);
    const double distance = to_centre.norm() / InnerRadius();
    const double homing =
        std::clamp((distance - config_.homing_start) / (1.0 - config_.homing_start), 0.0, 1.0);
    if (homing > 0.0) {
      const double heading = std::atan2(x(1, 0), x(0, 0));
      const double bearing = std::atan2(to_centre.y(), to_centre.x());
      omega += config_.max_turn_rate * homing * WrapAngle(bearing - heading);
    }
    omega = std::clamp(omega, -config_.max_turn_rate, config_.max_turn_rate);
    return Eigen::Vector2d(omega, speed);
  }

 private:
  const Sim2dConfig& config_;
  Eigen::Vector2d centre_;
  double speed_frequency_ = 0.0;
  double speed_phase_ = 0.0;
  double turn_frequency_[2] = {0.0, 0.0};
  double turn_phase_[2] = {0.0, 0.0};
};

Eigen::Vector2d CellCentre(const Sim2dConfig& config, int index) {
  const int columns = static_cast<int>(std::ceil(std::sqrt(config.num_robots)));
  return config.cell_size_m *
         Eigen::Vector2d(index % columns + 0.5, static_cast<double>(index / columns) + 0.5);
}

Eigen::Vector2d TagPosition(const lie::SE2::Element& x, const Eigen::Vector2d& lever_arm) {
  return x.block<2, 1>(0, 2) + x.topLeftCorner<2, 2>() * lever_arm;
}

// One range of an epoch: tag `tag_a` of `initiator` to tag `tag_b` of
// `responder`, robots 0-based.
struct RangedPair {
  int initiator = 0;
  int tag_a = 0;
  int responder = 0;
  int tag_b = 0;
};

// The ranges of epoch `epoch` (0, 1, ...) in the order they are drawn.
std::vector<RangedPair> RangedPairs(RangePattern pattern, int n, long epoch) {
  std::vector<RangedPair> out;
  switch (pattern) {
    case RangePattern::kAllPairs:
      for (int i = 0; i < n; ++i) {
        for (int j = i + 1; j < n; ++j) {
          for (int a = 0; a < 2; ++a) {
            for (int b = 0; b < 2; ++b) out.push_back({i, a, j, b});
          }
        }
      }
      break;
    case RangePattern::kTagPairInTurn: {
      const int tags = static_cast<int>(epoch % 4);
      for (int i = 0; i < n; ++i) {
        for (int j = i + 1; j < n; ++j) out.push_back({i, tags / 2, j, tags % 2});
      }
      break;
    }
    case RangePattern::kInitiatorInTurn: {
      const int i = static_cast<int>(epoch % n);
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        for (int a = 0; a < 2; ++a) {
          for (int b = 0; b < 2; ++b) out.push_back({i, a, j, b});
        }
      }
      break;
    }
  }
  return out;
}

// A generator per purpose, so that the truth does not depend on the noise
// levels and vice versa.
std::mt19937_64 Generator(std::uint64_t seed, int trial, int stream) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(trial), static_cast<std::uint32_t>(stream)};
  return std::mt19937_64(seq);
}

}  // namespace

std::string ToString(RangePattern pattern) {
  switch (pattern) {
    case RangePattern::kAllPairs:
      return "all_pairs";
    case RangePattern::kTagPairInTurn:
      return "tag_pair_in_turn";
    case RangePattern::kInitiatorInTurn:
      return "initiator_in_turn";
  }
  throw std::invalid_argument("ToString: not a RangePattern");
}

RangePattern ParseRangePattern(const std::string& name) {
  for (RangePattern pattern :
       {RangePattern::kAllPairs, RangePattern::kTagPairInTurn, RangePattern::kInitiatorInTurn}) {
    if (name == ToString(pattern)) return pattern;
  }
  throw std::invalid_argument("unknown range pattern '" + name +
                              "' (expected all_pairs, tag_pair_in_turn or initiator_in_turn)");
}

void Validate(const Sim2dConfig& config) {
  if (config.num_robots < 1) {
    throw std::invalid_argument(Field("num_robots", config.num_robots) + ": must be >= 1");
  }
  CheckPositive("duration_s", config.duration_s);
  CheckPositive("odometry_rate_hz", config.odometry_rate_hz);
  Divisor(config, "range_rate_hz", config.range_rate_hz);
  Divisor(config, "gps_rate_hz", config.gps_rate_hz);
  Divisor(config, "comm_rate_hz", config.comm_rate_hz);
  for (int r : config.gps_robots) {
    if (r < 1 || r > config.num_robots) {
      throw std::invalid_argument("Sim2dConfig.gps_robots: robot " + std::to_string(r) +
                                  " is outside 1.." + std::to_string(config.num_robots));
    }
  }
  for (const Eigen::Vector2d& arm : config.tag_lever_arms) {
    if (!lie::AllFinite(arm)) throw std::invalid_argument("Sim2dConfig.tag_lever_arms: not finite");
  }
  CheckNonNegative("gyro_std", config.gyro_std);
  CheckNonNegative("speed_std", config.speed_std);
  CheckNonNegative("lateral_std", config.lateral_std);
  CheckNonNegative("range_std", config.range_std);
  CheckNonNegative("gps_std", config.gps_std);
  CheckNonNegative("initial_heading_std", config.initial_heading_std);
  CheckNonNegative("initial_position_std", config.initial_position_std);
  CheckPositive("cell_size_m", config.cell_size_m);
  if (0.5 * config.cell_size_m - kCellMargin <= 0.0) {
    throw std::invalid_argument(Field("cell_size_m", config.cell_size_m) + ": must exceed " +
                                std::to_string(2.0 * kCellMargin));
  }
  CheckNonNegative("mean_speed_mps", config.mean_speed_mps);
  CheckNonNegative("speed_variation", config.speed_variation);
  if (config.speed_variation >= 1.0) {
    throw std::invalid_argument(Field("speed_variation", config.speed_variation) +
                                ": must be < 1 (the speed must stay positive)");
  }
  CheckNonNegative("turn_rate_amplitude", config.turn_rate_amplitude);
  CheckPositive("max_turn_rate", config.max_turn_rate);
  if (!(config.homing_start >= 0.0 && config.homing_start < 1.0)) {
    throw std::invalid_argument(Field("homing_start", config.homing_start) + ": must be in [0, 1)");
  }
}

const lie::SE2::Element& Sim2dTrial::Truth(int robot, double t) const {
  if (robot < 1 || robot > static_cast<int>(truth.size())) {
    throw std::out_of_range("Sim2dTrial::Truth: no robot " + std::to_string(robot));
  }
  const double k = std::round(t / truth_dt);
  if (std::abs(k * truth_dt - t) > 1e-9 || k < 0 || k > num_steps()) {
    throw std::out_of_range("Sim2dTrial::Truth: t = " + std::to_string(t) +
                            " is not on the truth grid [0, " +
                            std::to_string(num_steps() * truth_dt) + "]");
  }
  return truth[robot - 1][static_cast<size_t>(k)];
}

Sim2dTrial Simulate(const Sim2dConfig& config, std::uint64_t seed, int trial) {
  Validate(config);
  const int n = config.num_robots;
  const int range_every = Divisor(config, "range_rate_hz", config.range_rate_hz);
  const int gps_every = Divisor(config, "gps_rate_hz", config.gps_rate_hz);
  const int comm_every = Divisor(config, "comm_rate_hz", config.comm_rate_hz);
  const int num_steps = static_cast<int>(std::round(config.duration_s * config.odometry_rate_hz));
  const double dt = 1.0 / config.odometry_rate_hz;

  std::mt19937_64 motion_rng = Generator(seed, trial, 0);
  std::mt19937_64 noise_rng = Generator(seed, trial, 1);
  std::mt19937_64 belief_rng = Generator(seed, trial, 2);
  // One standard normal per generator: std::normal_distribution caches the
  // second value of each pair it draws, so sharing one would mix streams.
  std::normal_distribution<double> motion_normal, noise_normal, belief_normal;

  Sim2dTrial out;
  out.config = config;
  out.truth_dt = dt;
  out.truth.assign(n, {});
  std::vector<Driver> drivers;
  drivers.reserve(n);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int r = 0; r < n; ++r) {
    const Eigen::Vector2d centre = CellCentre(config, r);
    drivers.emplace_back(config, centre, motion_rng);
    const double radius = 0.3 * drivers.back().InnerRadius() * std::sqrt(unit(motion_rng));
    const double angle = 2.0 * kPi * unit(motion_rng);
    const double heading = kPi * (2.0 * unit(motion_rng) - 1.0);
    out.truth[r].reserve(num_steps + 1);
    out.truth[r].push_back(lie::SE2::Make(
        heading, centre + radius * Eigen::Vector2d(std::cos(angle), std::sin(angle))));
  }

  std::vector<bool> has_gps(n + 1, false);
  for (int r : config.gps_robots) has_gps[r] = true;
  const double range_variance = config.range_std * config.range_std;
  const Eigen::Matrix2d gps_covariance =
      config.gps_std * config.gps_std * Eigen::Matrix2d::Identity();

  // Every step's odometry, every epoch's ranges (as many as the first
  // epoch's), the GPS fixes and the slots: reserved at once, since a large
  // team's trial holds millions of events (12.5 million ranges with 65
  // robots), and growing the vector step by step copied them over again.
  const size_t ranges_per_epoch = RangedPairs(config.range_pattern, n, 0).size();
  out.events.reserve(static_cast<size_t>(num_steps) * n +
                     static_cast<size_t>(num_steps / range_every) * ranges_per_epoch +
                     static_cast<size_t>(num_steps / gps_every) * config.gps_robots.size() +
                     static_cast<size_t>(num_steps / comm_every));
  for (int k = 0; k < num_steps; ++k) {
    const double t_next = (k + 1) / config.odometry_rate_hz;
    for (int r = 0; r < n; ++r) {
      const lie::SE2::Element& x = out.truth[r].back();
      const Eigen::Vector2d u = drivers[r].Twist(k * dt, x);
      const double slip = config.lateral_std * motion_normal(motion_rng);
      out.truth[r].push_back(
          lie::SE2::Project(x * lie::SE2::Exp(dt * Eigen::Vector3d(u(0), u(1), slip))));
      Odometry odometry;
      odometry.robot = r + 1;
      odometry.dt = dt;
      const double gyro_noise = noise_normal(noise_rng);
      const double speed_noise = noise_normal(noise_rng);
      odometry.input =
          u - Eigen::Vector2d(config.gyro_std * gyro_noise, config.speed_std * speed_noise);
      out.events.push_back(Event{t_next, odometry});
    }
    const int step = k + 1;
    if (step % range_every == 0) {
      for (const RangedPair& pair : RangedPairs(config.range_pattern, n, step / range_every - 1)) {
        RangeMeasurement range;
        range.robot_i = pair.initiator + 1;
        range.tag_a = pair.tag_a;
        range.robot_j = pair.responder + 1;
        range.tag_b = pair.tag_b;
        range.variance = range_variance;
        range.heard_by_j = !config.ranges_initiator_only;
        const Eigen::Vector2d d =
            TagPosition(out.truth[pair.initiator].back(), config.tag_lever_arms[pair.tag_a]) -
            TagPosition(out.truth[pair.responder].back(), config.tag_lever_arms[pair.tag_b]);
        range.range = d.norm() + config.range_std * noise_normal(noise_rng);
        out.events.push_back(Event{t_next, range});
      }
    }
    if (step % gps_every == 0) {
      for (int r = 1; r <= n; ++r) {
        if (!has_gps[r]) continue;
        GpsMeasurement gps;
        gps.robot = r;
        gps.covariance = gps_covariance;
        const double ex = noise_normal(noise_rng);
        const double ey = noise_normal(noise_rng);
        gps.position =
            out.truth[r - 1].back().block<2, 1>(0, 2) + config.gps_std * Eigen::Vector2d(ex, ey);
        out.events.push_back(Event{t_next, gps});
      }
    }
    if (step % comm_every == 0) {
      out.events.push_back(Event{t_next, ExchangeSlot{step / comm_every - 1}});
    }
  }

  out.initial_covariance =
      Eigen::Vector3d(config.initial_heading_std * config.initial_heading_std,
                      config.initial_position_std * config.initial_position_std,
                      config.initial_position_std * config.initial_position_std)
          .asDiagonal();
  for (int r = 0; r < n; ++r) {
    Eigen::Vector3d e;
    for (int c = 0; c < 3; ++c) e(c) = belief_normal(belief_rng);
    e(0) *= config.initial_heading_std;
    e.tail<2>() *= config.initial_position_std;
    out.initial_mean.push_back(out.truth[r].front() * lie::SE2::Exp(-e));
  }
  return out;
}

Sim2dConfig Scenario(const std::string& name, int num_robots) {
  Sim2dConfig config;
  if (name == "S1") {
    if (num_robots < 2) {
      throw std::invalid_argument("scenario S1: num_robots must be >= 2, got " +
                                  std::to_string(num_robots));
    }
    config.num_robots = num_robots;
    config.gps_robots = {1};
    config.edges.clear();  // the star: robot 1 with every other
    for (int j = 2; j <= num_robots; ++j) config.edges.emplace_back(1, j);
  } else if (name == "S2") {
    if (num_robots != 4) {
      throw std::invalid_argument("scenario S2 has 4 robots, got num_robots = " +
                                  std::to_string(num_robots));
    }
    config.num_robots = 4;
    config.gps_robots = {1, 4};
    config.edges = {{1, 2}, {1, 3}, {1, 4}, {2, 4}, {3, 4}};
  } else {
    throw std::invalid_argument("unknown scenario '" + name + "' (expected S1 or S2)");
  }
  return config;
}

}  // namespace dclipse::datasets
