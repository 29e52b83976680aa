#include "experiments/miluv_trial.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "consensus/agent.h"
#include "datasets/sim3d.h"
#include "datasets/sim3d_models.h"
#include "experiments/simulated_trial.h"
#include "factors/altitude.h"
#include "factors/inter_robot_range.h"
#include "factors/range_to_anchor.h"

namespace dclipse::experiments {
namespace {

// The longest hold of an IMU sample at the window's start, in sample periods.
constexpr double kMaxHoldPeriods = 5.0;

// At one time: inputs, anchor ranges, inter-robot ranges, heights, the
// exchange slot (datasets/sim3d.h's order).
enum class Kind { kInput, kAnchorRange, kInterRobotRange, kHeight, kSlot };

struct Ordered {
  TeamEvent event;
  Kind kind;
};

void RequireOption(bool ok, const std::string& option, const std::string& why) {
  if (!ok) throw std::invalid_argument("MiluvTrialOptions." + option + ": " + why);
}

void Validate(const MiluvTrialOptions& options, int num_robots) {
  const auto is_robot = [&](int r) { return r >= 1 && r <= num_robots; };
  for (const auto& [i, j] : options.edges) {
    RequireOption(is_robot(i) && is_robot(j) && i != j, "edges",
                  "(" + std::to_string(i) + ", " + std::to_string(j) + ") is not a pair of robots");
  }
  for (int r : options.anchor_robots) {
    RequireOption(is_robot(r), "anchor_robots", std::to_string(r) + " is not a robot");
  }
  RequireOption(std::isfinite(options.start_s) && options.start_s >= 0.0, "start_s",
                "must be finite and >= 0");
  RequireOption(std::isfinite(options.duration_s) && options.duration_s >= 0.0, "duration_s",
                "must be finite and >= 0");
  const std::vector<std::pair<std::string, double>> positive = {
      {"comm_rate_hz", options.comm_rate_hz},
      {"altimeter_std", options.altimeter_std},
      {"max_speed_mps", options.max_speed_mps},
      {"max_yaw_rate", options.max_yaw_rate},
      {"initial_attitude_std", options.initial_attitude_std},
      {"initial_velocity_std", options.initial_velocity_std},
      {"initial_position_std", options.initial_position_std},
      {"initial_gyro_bias_std", options.initial_gyro_bias_std},
      {"initial_accel_bias_std", options.initial_accel_bias_std}};
  for (const auto& [name, value] : positive) {
    RequireOption(std::isfinite(value) && value > 0.0, name, "must be finite and > 0");
  }
}

// The trial's end: the requested duration, cut to the end of the shortest
// IMU and motion-capture stream.
double TrialDuration(const datasets::MiluvExperiment& experiment,
                     const MiluvTrialOptions& options) {
  double end = options.duration_s > 0.0 ? options.start_s + options.duration_s : INFINITY;
  for (size_t k = 0; k < experiment.robots.size(); ++k) {
    const datasets::MiluvRobot& robot = experiment.robots[k];
    if (robot.id != static_cast<int>(k) + 1 || robot.imu.empty() || robot.mocap.empty()) {
      throw std::invalid_argument("MiluvTrial: robot " + std::to_string(k + 1) + " (" + robot.name +
                                  ") must have id k + 1 and IMU and motion capture rows");
    }
    RequireOption(robot.mocap.front().time <= options.start_s, "start_s",
                  "before " + robot.name + "'s first motion capture row");
    // The first hold starts at start_s: the stream must have begun by then
    // (a row at most kMaxHoldPeriods periods later).
    const double period = robot.imu_config.update_rate_hz > 0.0
                              ? 1.0 / robot.imu_config.update_rate_hz
                          : robot.imu.size() > 1 ? robot.imu[1].time - robot.imu[0].time
                                                 : 0.0;
    RequireOption(robot.imu.front().time <= options.start_s + kMaxHoldPeriods * period, "start_s",
                  "before " + robot.name + "'s IMU starts");
    end = std::min({end, robot.imu.back().time, robot.mocap.back().time});
  }
  RequireOption(end > options.start_s, "start_s", "at or after the end of the data");
  return end - options.start_s;
}

lie::SE23::Element ExtendedPose(const Eigen::Quaterniond& q, const Eigen::Vector3d& v,
                                const Eigen::Vector3d& r) {
  lie::SE23::Element x = lie::SE23::Identity();
  x.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
  x.block<3, 1>(0, 3) = v;
  x.block<3, 1>(0, 4) = r;
  return x;
}

// Central difference of the positions at row k (one-sided at the ends).
Eigen::Vector3d MocapVelocity(const std::vector<datasets::MiluvMocapRow>& rows, size_t k) {
  if (rows.size() < 2) return Eigen::Vector3d::Zero();
  const size_t a = k == 0 ? 0 : k - 1;
  const size_t b = std::min(k + 1, rows.size() - 1);
  return (rows[b].position - rows[a].position) / (rows[b].time - rows[a].time);
}

// The measurements of the window [start_s, start_s + duration] at trial
// times, with the exchange slots; what is left out is counted in `dropped`.
class MeasurementBuilder {
 public:
  MeasurementBuilder(const datasets::MiluvExperiment& experiment, const MiluvTrialOptions& options,
                     double duration_s, std::map<std::string, long>& dropped)
      : experiment_(experiment), options_(options), duration_s_(duration_s), dropped_(dropped) {}

  std::vector<Ordered> Build() const {
    std::vector<Ordered> out;
    for (const datasets::MiluvRange& range : experiment_.ranges) {
      const double t = range.time - options_.start_s;
      if (t > 0.0 && t <= duration_s_) AddRange(range, t, out);
    }
    for (const datasets::MiluvRobot& robot : experiment_.robots) {
      for (const datasets::MiluvHeightRow& row : robot.height) {
        const double t = row.time - options_.start_s;
        if (t <= 0.0 || t > duration_s_) continue;
        auto factor = std::make_shared<factors::Altitude<lie::SE23>>(
            datasets::ImuPoseKey(robot.id), row.range,
            options_.altimeter_std * options_.altimeter_std, robot.height_bias);
        out.push_back({{t, RobotMeasurement{std::move(factor), {robot.id}}}, Kind::kHeight});
      }
    }
    for (long k = 0; (k + 1) / options_.comm_rate_hz <= duration_s_ + consensus::kSameInstant;
         ++k) {
      out.push_back({{(k + 1) / options_.comm_rate_hz, ExchangeSlot{k}}, Kind::kSlot});
    }
    return out;
  }

 private:
  bool IsEdge(int i, int j) const {
    return std::any_of(options_.edges.begin(), options_.edges.end(), [&](const auto& edge) {
      return (edge.first == i && edge.second == j) || (edge.first == j && edge.second == i);
    });
  }
  bool RangesToAnchors(int robot) const {
    return std::find(options_.anchor_robots.begin(), options_.anchor_robots.end(), robot) !=
           options_.anchor_robots.end();
  }
  const Eigen::Vector3d& LeverArm(int tag) const {
    return experiment_.robots.at(experiment_.RobotOfTag(tag) - 1).tags.at(tag);
  }

  void AddRange(const datasets::MiluvRange& range, double t, std::vector<Ordered>& out) const {
    const int from = experiment_.RobotOfTag(range.from_id);
    const double variance = range.std * range.std;
    if (experiment_.IsAnchor(range.to_id)) {
      if (!RangesToAnchors(from)) {
        ++dropped_["anchor range of a robot that ranges only to robots"];
        return;
      }
      auto factor = std::make_shared<factors::RangeToAnchor<lie::SE23>>(
          datasets::ImuPoseKey(from), range.range, experiment_.anchors.at(range.to_id), variance,
          LeverArm(range.from_id));
      out.push_back({{t, RobotMeasurement{std::move(factor), {from}}}, Kind::kAnchorRange});
      return;
    }
    const int to = experiment_.RobotOfTag(range.to_id);
    if (!IsEdge(from, to)) {
      ++dropped_["inter-robot range off the communication graph"];
      return;
    }
    std::vector<int> observers;
    for (int r : range.heard_by) {
      if (r == from || r == to) observers.push_back(r);
    }
    if (observers.empty()) {
      ++dropped_["inter-robot range heard by neither of its robots"];
      return;
    }
    auto factor = std::make_shared<factors::InterRobotRange<lie::SE23>>(
        datasets::ImuPoseKey(from), datasets::ImuPoseKey(to), range.range, variance,
        LeverArm(range.from_id), LeverArm(range.to_id));
    out.push_back({{t, RobotMeasurement{std::move(factor), observers}}, Kind::kInterRobotRange});
  }

  const datasets::MiluvExperiment& experiment_;
  const MiluvTrialOptions& options_;
  double duration_s_;
  std::map<std::string, long>& dropped_;
};

// Robot `robot`'s IMU holds over (0, duration], each cut at every time of
// `cuts` (ascending) inside it.
void AddInputs(const datasets::MiluvRobot& robot, double start_s, double duration_s,
               const std::vector<double>& cuts, std::vector<Ordered>& out) {
  double previous = 0.0;
  auto cut = cuts.begin();
  const auto emit = [&](const Eigen::Matrix<double, 6, 1>& u, double t) {
    out.push_back({{t, RobotInput{robot.id, InputSample(u), t - previous}}, Kind::kInput});
    previous = t;
  };
  for (const datasets::MiluvImuRow& row : robot.imu) {
    const double end = std::min(row.time - start_s, duration_s);
    if (end <= previous + consensus::kSameInstant) continue;
    Eigen::Matrix<double, 6, 1> u;
    u << row.gyro, row.accel;
    for (; cut != cuts.end() && *cut < end - consensus::kSameInstant; ++cut) {
      if (*cut > previous + consensus::kSameInstant) emit(u, *cut);
    }
    // An event within kSameInstant before the row's time: the hold ends at
    // the event, so that the event finds the state at its own time.
    emit(u, cut != cuts.end() && *cut < end ? *cut : end);
    if (end >= duration_s) break;
  }
}

}  // namespace

MiluvTrial::MiluvTrial(datasets::MiluvExperiment experiment, MiluvTrialOptions options)
    : experiment_(std::move(experiment)), options_(std::move(options)) {
  RequireOption(!experiment_.robots.empty(), "experiment", "has no robots");
  Validate(options_, num_robots());
  duration_s_ = TrialDuration(experiment_, options_);
  for (const datasets::MiluvRobot& robot : experiment_.robots) {
    const datasets::MiluvImuConfig& imu = robot.imu_config;
    models_.push_back(MakeImuRobotModel(
        filters::ImuModel(filters::ImuNoise{imu.gyro_noise_density, imu.accel_noise_density,
                                            imu.gyro_random_walk, imu.accel_random_walk}),
        options_.max_speed_mps, options_.max_yaw_rate));
  }

  std::vector<Ordered> events =
      MeasurementBuilder(experiment_, options_, duration_s_, dropped_).Build();
  std::vector<double> cuts;
  for (const Ordered& e : events) {
    cuts.push_back(e.event.time);
    if (e.kind == Kind::kInterRobotRange) inter_robot_times_.push_back(e.event.time);
  }
  std::sort(cuts.begin(), cuts.end());
  std::sort(inter_robot_times_.begin(), inter_robot_times_.end());
  for (const datasets::MiluvRobot& robot : experiment_.robots) {
    AddInputs(robot, options_.start_s, duration_s_, cuts, events);
  }
  std::stable_sort(events.begin(), events.end(), [](const Ordered& a, const Ordered& b) {
    if (a.event.time != b.event.time) return a.event.time < b.event.time;
    return a.kind < b.kind;
  });
  events_.reserve(events.size());
  for (Ordered& e : events) events_.push_back(std::move(e.event));
}

filters::Belief MiluvTrial::InitialBelief(const std::vector<int>& robots) const {
  const Eigen::Matrix<double, 15, 1> std_dev = datasets::InitialStdDev(
      options_.initial_attitude_std, options_.initial_velocity_std, options_.initial_position_std,
      options_.initial_gyro_bias_std, options_.initial_accel_bias_std);
  return datasets::MakeImuBelief(
      robots,
      [&](int robot) {
        filters::ImuState mean;  // zero biases
        mean.pose = Truth(robot, 0.0);
        return mean;
      },
      std_dev.array().square().matrix().asDiagonal());
}

lie::BlockValue MiluvTrial::TruePose(int robot, double t) const {
  return lie::GroupValue<lie::SE23>{Truth(robot, t)};
}

lie::SE23::Element MiluvTrial::Truth(int robot, double t) const {
  if (robot < 1 || robot > num_robots() || !(t >= -consensus::kSameInstant) ||
      !(t <= duration_s_ + consensus::kSameInstant)) {
    throw std::out_of_range("MiluvTrial: no truth of robot " + std::to_string(robot) + " at " +
                            std::to_string(t) + " s");
  }
  const std::vector<datasets::MiluvMocapRow>& rows = experiment_.robots[robot - 1].mocap;
  const double time = options_.start_s + std::clamp(t, 0.0, duration_s_);
  const auto after = std::lower_bound(
      rows.begin(), rows.end(), time,
      [](const datasets::MiluvMocapRow& row, double value) { return row.time < value; });
  const size_t b = std::min<size_t>(after - rows.begin(), rows.size() - 1);
  const size_t a = b == 0 ? 0 : b - 1;
  const double span = rows[b].time - rows[a].time;
  const double s = span > 0.0 ? std::clamp((time - rows[a].time) / span, 0.0, 1.0) : 1.0;
  return ExtendedPose(rows[a].orientation.slerp(s, rows[b].orientation),
                      (1.0 - s) * MocapVelocity(rows, a) + s * MocapVelocity(rows, b),
                      (1.0 - s) * rows[a].position + s * rows[b].position);
}

void MiluvTrial::ForEachEvent(const std::function<void(const TeamEvent&)>& visit) const {
  for (const TeamEvent& event : events_) visit(event);
}

std::vector<double> MiluvTrial::EvaluationTimes(double rate_hz) const {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("evaluation rate " + std::to_string(rate_hz) +
                                " Hz: must be finite and > 0");
  }
  std::vector<double> times = {0.0};
  for (long n = 1; n / rate_hz <= duration_s_; ++n) {
    const auto next = std::lower_bound(inter_robot_times_.begin(), inter_robot_times_.end(),
                                       n / rate_hz - consensus::kSameInstant);
    if (next == inter_robot_times_.end()) break;
    if (*next > times.back()) times.push_back(*next);
  }
  return times;
}

std::unique_ptr<MiluvTrial> LoadMiluvTrial(const std::string& root, const std::string& experiment,
                                           const MiluvTrialOptions& options) {
  return std::make_unique<MiluvTrial>(datasets::ReadMiluvExperiment(root, experiment), options);
}

}  // namespace dclipse::experiments
