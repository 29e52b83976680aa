// The MILUV multi-robot data set (Shalaby et al., decargroup/miluv) in its
// published layout, read as it is and written from the 3D simulator:
//
//   <root>/config/experiments.csv        experiment, num_robots,
//                                        num_tags_per_robot, num_anchors,
//                                        anchor_constellation, trajectory, ...
//   <root>/config/uwb/anchors.yaml       constellation -> anchor id -> "[x, y, z]" (m)
//   <root>/config/uwb/tags.yaml          ifo00k -> tag id -> "[x, y, z]" lever arm (m)
//   <root>/config/height/bias.yaml       ifo00k -> bias (m), subtracted from the height
//   <root>/config/imu/ifo00k/px4_imu.yaml  noise densities, random walks, update_rate
//   <root>/data/<experiment>/ifo00k/imu_px4.csv   timestamp, angular_velocity.{x,y,z},
//                                                 linear_acceleration.{x,y,z}
//   <root>/data/<experiment>/ifo00k/height.csv    timestamp, range
//   <root>/data/<experiment>/ifo00k/mocap.csv     timestamp, pose.position.{x,y,z},
//                                                 pose.orientation.{x,y,z,w}
//   <root>/data/<experiment>/ifo00k/uwb_range.csv timestamp, range, from_id, to_id,
//                                                 std [, gt_range, bias], others ignored
//
// Timestamps are seconds from the experiment's start; the quaternion is
// scalar-last and rotates body-frame vectors into the world (motion-capture)
// frame; gravity is along -z of that frame; the accelerometer reports
// specific force (about +9.8 m/s^2 along body z at rest). Robot k of an
// experiment is "ifo00k", k = 1..num_robots; its tags are the ids tags.yaml
// lists under it, anchors are the ids of the experiment's constellation.
//
// Reading. Files are read with datasets/csv.h: columns are found by name
// (any order, extra columns ignored; quoted fields may hold commas). Each
// file's rows are sorted by timestamp (a stable sort: rows of equal
// timestamps keep the file's order) and a row is dropped when it repeats the
// previous row's timestamp, as the devkit's drop_duplicates("timestamp")
// does; in uwb_range.csv a row is dropped when it repeats the previous row's
// timestamp, from_id and to_id (the rows are sorted by those three), since
// one instant may hold several ranges (the 3D simulator's ranging epochs).
// The dropped rows are counted in `dropped_duplicates`. A robot's
// uwb_range.csv holds the rows that involve one of its tags (as the devkit
// writes them). An inter-robot range is in both robots' files: rows of two
// files with equal timestamp, from_id, to_id and range are one range, held
// once with the robots whose files had it (`heard_by`), and must agree on
// std, gt_range and bias. An anchor range is heard by its tag's robot. An
// empty gt_range or bias field is no value. The ranges are ordered by
// (time, from_id, to_id, range). Optional files of the data set
// (imu_cam.csv, mag.csv, barometer.csv, uwb_passive.csv, uwb_cir.csv,
// images) are ignored.
//
// Bad input: a missing file or column, a malformed number, a non-finite
// value, a non-positive std, a tag or anchor id not in the configuration (or a
// range whose ids are both anchors, or both tags of one robot, or that does
// not involve the robot whose file has it), copies of a range that disagree,
// a tag id listed under two of the experiment's robots or equal to an anchor
// id, a quaternion of norm 0.1 or less (others are kept as stored, not
// normalized: real files have non-unit ones), an experiment not in
// experiments.csv or a robot without its configuration throws MiluvError naming the file (its path
// under the root as given), the line (1 = the header; 0 if the problem is not on one line) and the
// column
// ("" if none). In a YAML file the "column" is the key path, e.g.
// "ifo001/10" or "0b/3", and the line the value's where yaml-cpp gives it
// (0 for a duplicate id and a missing entry).
//
// Writing. WriteMiluv writes an experiment as a root of the same layout
// (config files with this experiment, its constellation and its robots only;
// each range in the uwb_range.csv of every robot that heard it), numbers in
// the shortest form that reads back to the same double, so that
// ReadMiluvExperiment(WriteMiluv(x)) == x exactly for an experiment as the
// reader returns it (sorted, no duplicates, valid values). FromSimulation
// converts a 3D simulator trial: IMU samples at their times, ranges with
// std = sqrt(variance) and gt_range from the truth, inter-robot ranges in
// both robots' files when both heard them, the altimeter's reading as the
// height, the truth at t = 0 and at every IMU sample's time as the motion
// capture.
#ifndef DCLIPSE_DATASETS_MILUV_H_
#define DCLIPSE_DATASETS_MILUV_H_

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "datasets/csv.h"
#include "datasets/sim3d.h"

namespace dclipse::datasets {

// The error of every bad input (file, line, column and problem; see
// datasets/csv.h for what() and the accessors).
using MiluvError = DataFileError;

// A row of config/experiments.csv (the columns the estimators need).
struct MiluvExperimentInfo {
  std::string name;
  int num_robots = 0;
  int num_tags_per_robot = 0;
  int num_anchors = 0;
  std::string anchor_constellation;
  std::string trajectory;
};

// config/imu/ifo00k/px4_imu.yaml.
struct MiluvImuConfig {
  double gyro_noise_density = 0.0;   // rad/s/sqrt(Hz)
  double accel_noise_density = 0.0;  // m/s^2/sqrt(Hz)
  double gyro_random_walk = 0.0;     // rad/s^2/sqrt(Hz)
  double accel_random_walk = 0.0;    // m/s^3/sqrt(Hz)
  double update_rate_hz = 0.0;
};

struct MiluvImuRow {
  double time = 0.0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // rad/s
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // m/s^2, specific force
};

struct MiluvHeightRow {
  double time = 0.0;
  double range = 0.0;  // m, before the bias is subtracted
};

struct MiluvMocapRow {
  double time = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body to world
};

struct MiluvRange {
  double time = 0.0;
  double range = 0.0;  // m
  int from_id = 0;     // a tag id
  int to_id = 0;       // a tag or an anchor id
  double std = 0.0;    // m
  std::optional<double> gt_range;
  std::optional<double> bias;
  std::vector<int> heard_by;  // robots k whose uwb_range.csv has the row, ascending
};

struct MiluvRobot {
  int id = 0;                           // k of ifo00k
  std::string name;                     // "ifo00k"
  std::map<int, Eigen::Vector3d> tags;  // tag id -> body-frame lever arm (m)
  double height_bias = 0.0;             // m
  MiluvImuConfig imu_config;
  std::vector<MiluvImuRow> imu;
  std::vector<MiluvHeightRow> height;
  std::vector<MiluvMocapRow> mocap;
};

struct MiluvExperiment {
  MiluvExperimentInfo info;
  std::map<int, Eigen::Vector3d> anchors;  // of info.anchor_constellation
  std::vector<MiluvRobot> robots;          // ifo001, ifo002, ... in order
  std::vector<MiluvRange> ranges;          // every robot's, inter-robot ones once, by time
  // Rows dropped as duplicates (file comment), per file that had any (path
  // relative to the root, e.g. "data/<experiment>/ifo001/imu_px4.csv").
  std::map<std::string, long> dropped_duplicates;

  // The robot whose tag this is (0 if none); a tag id's robot.
  int RobotOfTag(int tag_id) const;
  bool IsAnchor(int id) const { return anchors.count(id) > 0; }
};

// The files of <root>/config, every entry of each (robots by name "ifo00k").
struct MiluvConfig {
  std::vector<MiluvExperimentInfo> experiments;
  std::map<std::string, std::map<int, Eigen::Vector3d>> anchors;  // constellation -> id -> m
  std::map<std::string, std::map<int, Eigen::Vector3d>> tags;     // robot -> tag id -> lever arm
  std::map<std::string, double> height_bias;                      // robot -> m
  std::map<std::string, MiluvImuConfig> imu;                      // robot -> its px4_imu.yaml
};
MiluvConfig ReadMiluvConfig(const std::string& root);

// Reads experiment `experiment` of the MILUV root `root` (the whole
// configuration, as ReadMiluvConfig, then the experiment's robots' files).
MiluvExperiment ReadMiluvExperiment(const std::string& root, const std::string& experiment);

// Writes `experiment` as a MILUV root at `root` (created; existing files of
// the same names are replaced). Throws std::invalid_argument if it cannot be
// written so that it reads back (a robot whose id or name is not its place
// k = 1..N and "ifo00k", a range heard by no robot, by one that has neither
// of its tags, or whose heard_by is not ascending), MiluvError if a file
// cannot be written.
void WriteMiluv(const MiluvExperiment& experiment, const std::string& root);

// A 3D simulator trial as a MILUV experiment named `name` (constellation
// "sim", anchors 0..M-1, trajectory "simulated"; robot k's tags 10 k, 10 k + 1).
// A noise-free trial's ranges have std 0, which the reader rejects.
MiluvExperiment FromSimulation(const Sim3dTrial& trial, const std::string& name);

// One row of samples/uwb_range_30s.csv, the devkit's earlier single-file
// layout (../shared/datasets/miluv/README.md): absolute Unix timestamps, and
// every robot's motion-capture pose in every row (columns r_iw_a_ifo00k,
// "[x y z]", and q_ai_ifo00k, "[x y z w]").
struct MiluvSampleRow {
  MiluvRange range;                    // gt_range/bias as in the file; heard_by empty
  std::map<int, MiluvMocapRow> poses;  // robot k -> its pose at range.time
};
// Reads such a file with the same CSV code and error reporting: every row,
// in the file's order (none sorted or dropped; ids are not checked, there is
// no configuration), with the same range columns as uwb_range.csv (std > 0),
// and the pose of every robot whose r_iw_a_ifo00k column the header has (its
// q_ai_ifo00k column is then required).
std::vector<MiluvSampleRow> ReadMiluvSample(const std::string& path);

}  // namespace dclipse::datasets

#endif  // DCLIPSE_DATASETS_MILUV_H_
