// A MILUV experiment (datasets/miluv.h), real or exported from the 3D
// simulator, as the estimators see it (experiments/trial.h), set up as the
// paper's experiment: robots `anchor_robots` range to the anchors, the others
// only to robots; inter-robot ranges of the communication graph's edges;
// every robot's altimeter; exchange slot k at (k + 1) / comm_rate_hz.
//
// Time: the trial's t = 0 is the data's `start_s`; it ends `duration_s`
// later (0: at the end of the shortest IMU stream), or earlier if a robot's
// IMU or motion capture ends first.
//
// Inputs. An IMU row at data time t_k is held over (t_{k-1}, t_k] (the 3D
// simulator's convention, datasets/sim3d.h); the first row after start_s
// also over (start_s, t_0]. The robots' IMUs are not synchronized, so each
// robot's hold is cut at the time of every event of the trial (a
// measurement or an exchange slot): at every event every
// robot's own state is at the event's time, as the estimators need for a
// measurement between two robots and for an evaluation. A cut splits one
// hold into two with the same sample, so the discretization does not
// change.
//
// A measurement from the data time start_s + t is at t.
//
// Measurements: anchor range -> factors::RangeToAnchor<SE23> with its tag's
// lever arm; inter-robot range -> factors::InterRobotRange<SE23> over
// (from robot, to robot), observed by the robots whose files had it
// (datasets::MiluvRange::heard_by); height -> factors::Altitude<SE23> with
// the robot's bias; variance std^2 (altimeter: altimeter_std^2). Dropped, and
// counted in dropped(): anchor ranges of a robot not in anchor_robots,
// inter-robot ranges between robots that are not an edge, ranges whose
// heard_by has none of their two robots.
//
// Truth (motion capture, 120 Hz in MILUV): at t between rows k and k + 1,
// the attitude is the slerp of the two quaternions, the position the linear
// interpolation; the velocity, which motion capture does not give, is the
// linear interpolation of central differences of the positions at the rows
// (one-sided at the ends).
//
// The initial belief: every robot's truth at t = 0 with zero biases and
// P_0 = diag of the `initial_*_std` (the same for every estimator, as the
// paper assumes the initialization known). Robot k's model: consensus::ImuRobot
// with its own IMU configuration (MILUV's three px4_imu.yaml differ: ifo002's
// accelerometer random walk is 8 times ifo001's) and the zero RMI's envelope of
// MakeImuRobotModel (experiments/simulated_trial.h).
//
// Contract: the constructor throws std::invalid_argument naming the option
// (an edge or anchor robot outside 1..N, a non-positive rate or std, a
// window that starts before a robot's motion capture or more than 5 IMU
// periods before its IMU, or after the end of the data) or the robot (ids
// not 1..N in order, no IMU or motion capture rows). Gaps inside an IMU
// stream are held over, not detected. TruePose throws std::out_of_range
// outside [0, duration].
#ifndef DCLIPSE_EXPERIMENTS_MILUV_TRIAL_H_
#define DCLIPSE_EXPERIMENTS_MILUV_TRIAL_H_

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "datasets/miluv.h"
#include "experiments/trial.h"

namespace dclipse::experiments {

struct MiluvTrialOptions {
  double start_s = 0.0;     // data time of the trial's t = 0
  double duration_s = 0.0;  // 0: to the end of the data
  double comm_rate_hz = 3.0;
  std::vector<std::pair<int, int>> edges = {{1, 2}, {1, 3}};
  std::vector<int> anchor_robots = {2, 3};
  // The rest default to the 3D simulator's (datasets::Sim3dConfig).
  double altimeter_std = datasets::Sim3dConfig{}.altimeter_std;  // m (height.csv has no std)
  // The zero RMI's motion envelope.
  double max_speed_mps = datasets::Sim3dConfig{}.max_speed_mps;
  double max_yaw_rate = datasets::Sim3dConfig{}.max_yaw_rate;  // rad/s
  // P_0.
  double initial_attitude_std = datasets::Sim3dConfig{}.initial_attitude_std;      // rad
  double initial_velocity_std = datasets::Sim3dConfig{}.initial_velocity_std;      // m/s
  double initial_position_std = datasets::Sim3dConfig{}.initial_position_std;      // m
  double initial_gyro_bias_std = datasets::Sim3dConfig{}.initial_gyro_bias_std;    // rad/s
  double initial_accel_bias_std = datasets::Sim3dConfig{}.initial_accel_bias_std;  // m/s^2
};

class MiluvTrial final : public Trial {
 public:
  MiluvTrial(datasets::MiluvExperiment experiment, MiluvTrialOptions options = {});

  int num_robots() const override { return static_cast<int>(experiment_.robots.size()); }
  consensus::TeamModels robot_models() const override { return models_; }
  std::vector<std::pair<int, int>> edges() const override { return options_.edges; }
  filters::Belief InitialBelief(const std::vector<int>& robots) const override;
  lie::BlockValue TruePose(int robot, double t) const override;
  void ForEachEvent(const std::function<void(const TeamEvent&)>& visit) const override;

  double duration_s() const { return duration_s_; }
  const datasets::MiluvExperiment& experiment() const { return experiment_; }
  // Measurements left out, by reason.
  const std::map<std::string, long>& dropped() const { return dropped_; }

  // Evaluation times: 0, then for n = 1, 2, .. the first inter-robot range at
  // or after n / rate_hz (at an inter-robot range every robot's belief of
  // every neighbour is current, consensus/protocol.h), up to the duration.
  // They are times of the trial's events, so every robot's own state is at
  // them too. Throws std::invalid_argument if the rate is not positive.
  std::vector<double> EvaluationTimes(double rate_hz) const;

 private:
  // Robot r's truth (pose) at trial time t.
  lie::SE23::Element Truth(int robot, double t) const;

  datasets::MiluvExperiment experiment_;
  MiluvTrialOptions options_;
  double duration_s_ = 0.0;
  consensus::TeamModels models_;
  std::vector<TeamEvent> events_;  // by time; at a time inputs first, as in datasets/sim3d.h
  std::vector<double> inter_robot_times_;
  std::map<std::string, long> dropped_;
};

// Reads experiment `experiment` of the MILUV root `root` as a trial.
std::unique_ptr<MiluvTrial> LoadMiluvTrial(const std::string& root, const std::string& experiment,
                                           const MiluvTrialOptions& options);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_MILUV_TRIAL_H_
