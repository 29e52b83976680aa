// The MILUV loader and writer (datasets/miluv.h) and its CSV code
// (datasets/csv.h):
//   - a small root in the real layout, written here: every value read, and
//     one spoiled copy per kind of bad input, naming file, line and column;
//   - the real configuration files of ../shared/datasets/miluv/config;
//   - a 3D simulator trial: FromSimulation holds the trial's data, and
//     WriteMiluv then ReadMiluvExperiment gives it back exactly;
//   - the real sample of ../shared/datasets/miluv/samples: the inter-robot
//     range factors at the motion-capture poses predict the devkit's
//     gt_range, and the EKF's NIS gate passes the ranges within 3 sigma.
// The tests of the shared folder skip, saying so, when it is absent.
#include "datasets/miluv.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "datasets/sim3d.h"
#include "datasets/sim3d_models.h"
#include "factors/inter_robot_range.h"
#include "filters/ekf.h"
#include "lie/composite.h"

namespace dclipse::datasets {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

const std::string kMiluvRoot = DCLIPSE_SHARED_DIR "/datasets/miluv";

// A fresh folder for the running test, removed when it ends.
class TempFolder {
 public:
  TempFolder() {
    static int count = 0;
    const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = (fs::path(::testing::TempDir()) / ("dclipse_miluv_" + std::to_string(getpid()) + "_" +
                                               test->name() + "_" + std::to_string(count++)))
                .string();
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempFolder() { fs::remove_all(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

using Files = std::map<std::string, std::string>;  // path under the root -> text

void WriteFiles(const std::string& root, const Files& files) {
  for (const auto& [relative, text] : files) {
    const fs::path path = fs::path(root) / relative;
    fs::create_directories(path.parent_path());
    std::ofstream(path) << text;
  }
}

// ---------------------------------------------------------------------------
// Exact comparison of experiments (every field).

void ExpectSameRobot(const MiluvRobot& a, const MiluvRobot& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.tags, b.tags) << a.name;
  EXPECT_EQ(a.height_bias, b.height_bias) << a.name;
  EXPECT_EQ(a.imu_config.gyro_noise_density, b.imu_config.gyro_noise_density) << a.name;
  EXPECT_EQ(a.imu_config.accel_noise_density, b.imu_config.accel_noise_density) << a.name;
  EXPECT_EQ(a.imu_config.gyro_random_walk, b.imu_config.gyro_random_walk) << a.name;
  EXPECT_EQ(a.imu_config.accel_random_walk, b.imu_config.accel_random_walk) << a.name;
  EXPECT_EQ(a.imu_config.update_rate_hz, b.imu_config.update_rate_hz) << a.name;
  ASSERT_EQ(a.imu.size(), b.imu.size()) << a.name;
  for (size_t i = 0; i < a.imu.size(); ++i) {
    EXPECT_TRUE(a.imu[i].time == b.imu[i].time && a.imu[i].gyro == b.imu[i].gyro &&
                a.imu[i].accel == b.imu[i].accel)
        << a.name << " IMU row " << i << " at " << a.imu[i].time;
  }
  ASSERT_EQ(a.height.size(), b.height.size()) << a.name;
  for (size_t i = 0; i < a.height.size(); ++i) {
    EXPECT_TRUE(a.height[i].time == b.height[i].time && a.height[i].range == b.height[i].range)
        << a.name << " height row " << i;
  }
  ASSERT_EQ(a.mocap.size(), b.mocap.size()) << a.name;
  for (size_t i = 0; i < a.mocap.size(); ++i) {
    EXPECT_TRUE(a.mocap[i].time == b.mocap[i].time && a.mocap[i].position == b.mocap[i].position &&
                a.mocap[i].orientation.coeffs() == b.mocap[i].orientation.coeffs())
        << a.name << " mocap row " << i << " at " << a.mocap[i].time;
  }
}

void ExpectSameRange(const MiluvRange& a, const MiluvRange& b, size_t i) {
  EXPECT_EQ(a.time, b.time) << "range " << i;
  EXPECT_EQ(a.range, b.range) << "range " << i;
  EXPECT_EQ(a.from_id, b.from_id) << "range " << i;
  EXPECT_EQ(a.to_id, b.to_id) << "range " << i;
  EXPECT_EQ(a.std, b.std) << "range " << i;
  EXPECT_EQ(a.gt_range, b.gt_range) << "range " << i;
  EXPECT_EQ(a.bias, b.bias) << "range " << i;
  EXPECT_EQ(a.heard_by, b.heard_by) << "range " << i;
}

void ExpectSameExperiment(const MiluvExperiment& a, const MiluvExperiment& b) {
  EXPECT_EQ(a.info.name, b.info.name);
  EXPECT_EQ(a.info.num_robots, b.info.num_robots);
  EXPECT_EQ(a.info.num_tags_per_robot, b.info.num_tags_per_robot);
  EXPECT_EQ(a.info.num_anchors, b.info.num_anchors);
  EXPECT_EQ(a.info.anchor_constellation, b.info.anchor_constellation);
  EXPECT_EQ(a.info.trajectory, b.info.trajectory);
  EXPECT_EQ(a.anchors, b.anchors);
  EXPECT_EQ(a.dropped_duplicates, b.dropped_duplicates);
  ASSERT_EQ(a.robots.size(), b.robots.size());
  for (size_t k = 0; k < a.robots.size(); ++k) ExpectSameRobot(a.robots[k], b.robots[k]);
  ASSERT_EQ(a.ranges.size(), b.ranges.size());
  for (size_t i = 0; i < a.ranges.size(); ++i) ExpectSameRange(a.ranges[i], b.ranges[i], i);
}

// ---------------------------------------------------------------------------
// A small root in the real layout: experiment "exp_a", three robots, anchor
// constellation "c1". Columns in shuffled orders with extra ones, a quoted
// field with a comma, rows out of order, a repeated IMU timestamp and a
// repeated range, an inter-robot range in both robots' files (twice), one
// in one file only, and a file without the gt_range and bias columns.

std::string ImuYaml(const std::string& accel_density, const std::string& accel_walk,
                    const std::string& gyro_density, const std::string& gyro_walk) {
  return "#Accelerometer\naccelerometer_noise_density: " + accel_density +
         " \naccelerometer_random_walk: " + accel_walk +
         " \n\n#Gyroscope\ngyroscope_noise_density: " + gyro_density +
         " \ngyroscope_random_walk: " + gyro_walk +
         " \n\nrostopic: '/ifo001/mavros/imu/data_raw'\nupdate_rate: 200.0\n\n";
}

Files FixtureFiles() {
  return {
      {"config/experiments.csv",
       "experiment,num_robots,num_tags_per_robot,num_anchors,anchor_constellation,trajectory,"
       "cir_bool,obstacles_bool,apriltags_bool,barometer_bool\n"
       "exp_b,1,1,1,c2,Linear,true,false,false,\n"
       "exp_a,3,2,3,c1,random3,false,false,true,true\n"},
      {"config/uwb/anchors.yaml",
       "# The UWB anchor constellations\n"
       "\"c1\":\n"
       "    \"0\": \"[1.5, 2.25, 1.75]\"\n"
       "    \"1\": \"[-1.5, 2.0, 1.5]\"\n"
       "    \"2\": \"[0.0, -2.5, 1.25]\"\n"
       "\n"
       "\"c2\":\n"
       "    \"0\": \"[9.0, 9.0, 9.0]\"\n"},
      {"config/uwb/tags.yaml",
       "# The UWB tags' moment arms\n"
       "ifo001:\n  \"10\": \"[0.13189, -0.17245, -0.05249]\"\n"
       "  \"11\": \"[-0.17542, 0.15712, -0.05307]\"\n\n"
       "ifo002:\n  \"20\": \"[0.16544, -0.15085, -0.03456]\"\n"
       "  \"21\": \"[-0.15467, 0.16972, -0.01680]\"\n\n"
       "ifo003:\n  \"30\": \"[0.16685, -0.18113, -0.05576]\"\n"
       "  \"31\": \"[-0.13485, 0.15468, -0.05164]\"\n"},
      {"config/height/bias.yaml",
       "# The height bias\n\nifo001:\n  \"-0.0924\"\n\nifo002:\n  \"-0.0088\"\n\n"
       "ifo003:\n  \"-0.1207\"\n"},
      {"config/imu/ifo001/px4_imu.yaml", ImuYaml("0.002397367389767996", "0.00023355513441952419",
                                                 "0.0005456081828071378", "3.625839834648232e-05")},
      {"config/imu/ifo002/px4_imu.yaml", ImuYaml("0.5", "0.25", "0.125", "2e-3")},
      {"config/imu/ifo003/px4_imu.yaml", ImuYaml("1", "2", "3", "4")},
      // Robot 1: shuffled columns and extra ones, rows out of order.
      {"data/exp_a/ifo001/imu_px4.csv",
       "linear_acceleration.z,timestamp,angular_velocity.x,header.seq,linear_acceleration.x,"
       "angular_velocity.z,angular_velocity.y,linear_acceleration.y\n"
       "9.81,0.01,0.125,2,0.25,-0.375,0.5,-0.0625\n"
       "9.79,0.005,0.1,1,0.2,0.3,0.4,0.6\n"
       "9.5,0.01,1,3,2,3,4,5\n"},
      {"data/exp_a/ifo001/height.csv",
       "header.frame_id,range,timestamp\n"
       "\"hrlv, ifo001\",0.75,0.02\n"
       "\"hrlv, ifo001\",0.5,0.01\n"},
      {"data/exp_a/ifo001/mocap.csv",
       "pose.orientation.w,pose.position.z,timestamp,pose.orientation.x,pose.position.x,"
       "pose.orientation.y,pose.position.y,pose.orientation.z\n"
       "0.5,1.25,0.0,0.5,0.125,0.5,-0.25,0.5\n"},
      {"data/exp_a/ifo001/uwb_range.csv",
       "pair,to_id,timestamp,std,range,from_id,bias,gt_range,tx1\n"
       "\"(10, 0)\",0,0.1,0.125,2.5,10,0.0625,2.4375,1\n"
       "\"(11, 20)\",20,0.2,0.25,1.75,11,-0.03125,1.78125,2\n"
       "\"(10, 31)\",31,0.3,0.2,3.5,10,0.1,3.4,3\n"
       "\"(11, 2)\",2,0.05,0.1,4.25,11,0.25,4.0,4\n"
       "\"(11, 2)\",2,0.05,0.1,9.0,11,5.0,4.0,5\n"},
      // Robot 2: the devkit's column order.
      {"data/exp_a/ifo002/imu_px4.csv",
       "timestamp,angular_velocity.x,angular_velocity.y,angular_velocity.z,"
       "linear_acceleration.x,linear_acceleration.y,linear_acceleration.z\n"
       "0.005,0.01,0.02,0.03,0.04,0.05,9.8\n"},
      {"data/exp_a/ifo002/height.csv", "timestamp,range\n0.01,0.4\n"},
      {"data/exp_a/ifo002/mocap.csv",
       "timestamp,pose.position.x,pose.position.y,pose.position.z,pose.orientation.x,"
       "pose.orientation.y,pose.orientation.z,pose.orientation.w\n"
       "0.0,1,2,3,0,0,0,1\n"},
      {"data/exp_a/ifo002/uwb_range.csv",
       "timestamp,range,from_id,to_id,std,gt_range,bias\n"
       "0.2,1.75,11,20,0.25,1.78125,-0.03125\n"
       "0.15,3.0,21,1,0.3,,\n"
       "0.2,2.0,20,30,0.15,,\n"},
      // Robot 3: no gt_range and bias columns.
      {"data/exp_a/ifo003/imu_px4.csv",
       "timestamp,angular_velocity.x,angular_velocity.y,angular_velocity.z,"
       "linear_acceleration.x,linear_acceleration.y,linear_acceleration.z\n"
       "0.005,-1,-2,-3,-4,-5,-6\n"},
      {"data/exp_a/ifo003/height.csv", "timestamp,range\n0.01,1.5e-1\n"},
      {"data/exp_a/ifo003/mocap.csv",
       "timestamp,pose.position.x,pose.position.y,pose.position.z,pose.orientation.x,"
       "pose.orientation.y,pose.orientation.z,pose.orientation.w\n"
       "0.0,-1,-2,-3,0,0,1,0\n"},
      {"data/exp_a/ifo003/uwb_range.csv",
       "timestamp,from_id,to_id,range,std\n0.2,20,30,2.0,0.15\n"},
  };
}

MiluvRobot ExpectedRobot(int k, std::map<int, Eigen::Vector3d> tags, double bias,
                         MiluvImuConfig imu_config) {
  MiluvRobot robot;
  robot.id = k;
  robot.name = "ifo00" + std::to_string(k);
  robot.tags = std::move(tags);
  robot.height_bias = bias;
  robot.imu_config = imu_config;
  return robot;
}

MiluvExperiment ExpectedFixture() {
  MiluvExperiment x;
  x.info = {"exp_a", 3, 2, 3, "c1", "random3"};
  x.anchors = {{0, {1.5, 2.25, 1.75}}, {1, {-1.5, 2.0, 1.5}}, {2, {0.0, -2.5, 1.25}}};
  x.robots = {
      ExpectedRobot(1, {{10, {0.13189, -0.17245, -0.05249}}, {11, {-0.17542, 0.15712, -0.05307}}},
                    -0.0924,
                    {0.0005456081828071378, 0.002397367389767996, 3.625839834648232e-05,
                     0.00023355513441952419, 200.0}),
      ExpectedRobot(2, {{20, {0.16544, -0.15085, -0.03456}}, {21, {-0.15467, 0.16972, -0.01680}}},
                    -0.0088, {0.125, 0.5, 2e-3, 0.25, 200.0}),
      ExpectedRobot(3, {{30, {0.16685, -0.18113, -0.05576}}, {31, {-0.13485, 0.15468, -0.05164}}},
                    -0.1207, {3.0, 1.0, 4.0, 2.0, 200.0})};
  MiluvRobot& r1 = x.robots[0];
  r1.imu = {{0.005, {0.1, 0.4, 0.3}, {0.2, 0.6, 9.79}},
            {0.01, {0.125, 0.5, -0.375}, {0.25, -0.0625, 9.81}}};  // the first 0.01 row kept
  r1.height = {{0.01, 0.5}, {0.02, 0.75}};
  r1.mocap = {{0.0, {0.125, -0.25, 1.25}, Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5)}};
  x.robots[1].imu = {{0.005, {0.01, 0.02, 0.03}, {0.04, 0.05, 9.8}}};
  x.robots[1].height = {{0.01, 0.4}};
  x.robots[1].mocap = {{0.0, {1.0, 2.0, 3.0}, Eigen::Quaterniond(1.0, 0.0, 0.0, 0.0)}};
  x.robots[2].imu = {{0.005, {-1.0, -2.0, -3.0}, {-4.0, -5.0, -6.0}}};
  x.robots[2].height = {{0.01, 0.15}};
  x.robots[2].mocap = {{0.0, {-1.0, -2.0, -3.0}, Eigen::Quaterniond(0.0, 0.0, 0.0, 1.0)}};
  // By (time, from_id, to_id, range); the second (0.05, 11, 2) row dropped.
  x.ranges = {{0.05, 4.25, 11, 2, 0.1, 4.0, 0.25, {1}},
              {0.1, 2.5, 10, 0, 0.125, 2.4375, 0.0625, {1}},
              {0.15, 3.0, 21, 1, 0.3, std::nullopt, std::nullopt, {2}},
              {0.2, 1.75, 11, 20, 0.25, 1.78125, -0.03125, {1, 2}},
              {0.2, 2.0, 20, 30, 0.15, std::nullopt, std::nullopt, {2, 3}},
              {0.3, 3.5, 10, 31, 0.2, 3.4, 0.1, {1}}};
  x.dropped_duplicates = {{"data/exp_a/ifo001/imu_px4.csv", 1},
                          {"data/exp_a/ifo001/uwb_range.csv", 1}};
  return x;
}

TEST(MiluvReadTest, ReadsEveryValueOfTheFixture) {
  TempFolder root;
  WriteFiles(root.path(), FixtureFiles());
  const MiluvExperiment x = ReadMiluvExperiment(root.path(), "exp_a");
  ExpectSameExperiment(x, ExpectedFixture());
  EXPECT_EQ(x.RobotOfTag(21), 2);
  EXPECT_EQ(x.RobotOfTag(2), 0);
  EXPECT_TRUE(x.IsAnchor(2));
  EXPECT_FALSE(x.IsAnchor(10));
}

TEST(MiluvReadTest, ReadsTheWholeConfiguration) {
  TempFolder root;
  WriteFiles(root.path(), FixtureFiles());
  const MiluvConfig config = ReadMiluvConfig(root.path());
  ASSERT_EQ(config.experiments.size(), 2u);
  EXPECT_EQ(config.experiments[0].name, "exp_b");
  EXPECT_EQ(config.experiments[0].num_tags_per_robot, 1);
  EXPECT_EQ(config.experiments[0].trajectory, "Linear");
  EXPECT_EQ(config.anchors.size(), 2u);
  EXPECT_EQ(config.anchors.at("c2").at(0), Eigen::Vector3d(9.0, 9.0, 9.0));
  EXPECT_EQ(config.tags.size(), 3u);
  EXPECT_EQ(config.height_bias.size(), 3u);
  EXPECT_EQ(config.imu.size(), 3u);
  EXPECT_EQ(config.imu.at("ifo003").gyro_random_walk, 4.0);
}

// WriteMiluv of what was read reads back the same experiment, except that
// the dropped rows are not written.
TEST(MiluvReadTest, TheFixtureRewrittenReadsBackTheSame) {
  TempFolder root, copy;
  WriteFiles(root.path(), FixtureFiles());
  const MiluvExperiment x = ReadMiluvExperiment(root.path(), "exp_a");
  WriteMiluv(x, copy.path());
  MiluvExperiment expected = x;
  expected.dropped_duplicates.clear();
  ExpectSameExperiment(ReadMiluvExperiment(copy.path(), "exp_a"), expected);
}

// ---------------------------------------------------------------------------
// Bad input: one spoiled copy of the fixture per case.

struct BadCopy {
  std::string name;
  std::string file;      // path under the root of the spoiled file
  std::string old_text;  // replaced by new_text; the file removed if both are empty
  std::string new_text;
  std::string error_file;  // the file the error names ("" = `file`)
  long line;               // -1: not checked
  std::string column;
  std::string problem;  // part of what()
  std::string experiment = "exp_a";
};

// The line (1-based) of `files.at(file)` that holds `text`.
long LineWith(const Files& files, const std::string& file, const std::string& text) {
  const std::string& content = files.at(file);
  const size_t at = content.find(text);
  return at == std::string::npos ? -1 : 1 + std::count(content.begin(), content.begin() + at, '\n');
}

std::vector<BadCopy> BadCopies(const Files& f) {
  const std::string r1 = "data/exp_a/ifo001/", r2 = "data/exp_a/ifo002/", r3 = "data/exp_a/ifo003/";
  const std::string anchors = "config/uwb/anchors.yaml", tags = "config/uwb/tags.yaml";
  const std::string biases = "config/height/bias.yaml", imu3 = "config/imu/ifo003/px4_imu.yaml";
  return {
      {"missing data file", r2 + "height.csv", "", "", "", 0, "", "missing file"},
      {"missing column", r2 + "height.csv", "timestamp,range", "timestamp,rng", "", 1, "range",
       "missing column"},
      {"malformed number", r1 + "imu_px4.csv", "0.125,2", "0.1.25,2", "", 2, "angular_velocity.x",
       "malformed number \"0.1.25\""},
      {"non-finite value", r1 + "mocap.csv", "1.25,0.0", "inf,0.0", "", 2, "pose.position.z",
       "non-finite value"},
      {"non-finite timestamp", r1 + "height.csv", ",0.02", ",nan", "", 2, "timestamp",
       "non-finite value"},
      {"zero quaternion", r1 + "mocap.csv", "0.5,1.25,0.0,0.5,0.125,0.5,-0.25,0.5",
       "0,1.25,0.0,0,0.125,0,-0.25,0", "", 2, "pose.orientation.w", "quaternion of norm"},
      {"zero std", r2 + "uwb_range.csv", "0.3,,", "0,,", "", 3, "std", "non-positive std"},
      {"negative std", r3 + "uwb_range.csv", "2.0,0.15", "2.0,-0.15", "", 2, "std",
       "non-positive std"},
      {"malformed id", r1 + "uwb_range.csv", ",10,0.0625", ",10.5,0.0625", "", 2, "from_id",
       "malformed integer"},
      {"unknown tag", r1 + "uwb_range.csv", ",10,0.0625", ",12,0.0625", "", 2, "from_id",
       "unknown tag id 12"},
      {"unknown anchor", r1 + "uwb_range.csv", "\"(10, 0)\",0,", "\"(10, 0)\",7,", "", 2, "to_id",
       "unknown tag or anchor id 7"},
      {"two anchors", r2 + "uwb_range.csv", "0.15,3.0,21,1", "0.15,3.0,2,1", "", 3, "from_id",
       "two anchors"},
      {"an anchor as from_id", r2 + "uwb_range.csv", "0.15,3.0,21,1", "0.15,3.0,1,21", "", 3,
       "from_id", "anchor 1 is not a tag"},
      {"two tags of one robot", r2 + "uwb_range.csv", "0.2,2.0,20,30", "0.2,2.0,20,21", "", 4,
       "to_id", "both on ifo002"},
      {"another robot's range", r3 + "uwb_range.csv", "0.2,20,30", "0.2,20,10", "", 2, "from_id",
       "neither 20 nor 10 is a tag of ifo003"},
      {"copies that disagree", r3 + "uwb_range.csv", "2.0,0.15", "2.0,0.5", "", 2, "std",
       "differs from the copy of this range in ifo002's uwb_range.csv"},
      {"too many fields", r2 + "height.csv", "0.01,0.4", "0.01,0.4,9", "", 2, "",
       "3 fields, the header has 2"},
      {"unterminated quote", r1 + "height.csv", "\"hrlv, ifo001\",0.75", "\"hrlv, ifo001,0.75", "",
       2, "", "unterminated quote"},
      {"unknown experiment", "config/experiments.csv", "", "", "config/experiments.csv", 0,
       "experiment", "no experiment \"exp_z\"", "exp_z"},
      {"unknown constellation", "config/experiments.csv", ",c1,", ",c9,", anchors, 0, "c9",
       "no entry \"c9\""},
      {"robot without tags", tags, "ifo003:", "ifo004:", "", 0, "ifo003", "no entry \"ifo003\""},
      {"robot without a height bias", biases, "ifo003:", "ifo009:", "", 0, "ifo003",
       "no entry \"ifo003\""},
      {"robot without an IMU configuration", imu3, "", "", "", 0, "", "missing file"},
      {"malformed count", "config/experiments.csv", "exp_a,3,", "exp_a,three,",
       "config/experiments.csv", 3, "num_robots", "malformed integer"},
      {"an anchor with two coordinates", anchors, "[0.0, -2.5, 1.25]", "[0.0, -2.5]", "",
       LineWith(f, anchors, "[0.0, -2.5, 1.25]"), "c1/2", "not a bracketed list of 3 numbers"},
      {"a tag id that is not a number", tags, "\"21\"", "\"2x\"", "", LineWith(f, tags, "\"21\""),
       "ifo002/2x", "malformed integer"},
      {"a tag id that is an anchor's", tags, "\"21\"", "\"1\"", "", 0, "ifo002/1",
       "tag id is an anchor's"},
      {"a malformed height bias", biases, "\"-0.0088\"", "\"-0.0088m\"", "",
       LineWith(f, biases, "\"-0.0088\""), "ifo002", "malformed number"},
      {"a malformed IMU rate", imu3, "update_rate: 200.0", "update_rate: fast", "",
       LineWith(f, imu3, "update_rate"), "update_rate", "malformed number"},
      {"a missing IMU entry", imu3, "gyroscope_random_walk", "gyro_random_walk", "", 0,
       "gyroscope_random_walk", "missing entry"},
      {"not YAML", biases, "ifo002:\n", "ifo002: [\n", "", -1, "", "not YAML"},
  };
}

TEST(MiluvReadTest, EveryBadInputNamesItsFileLineAndColumn) {
  const Files good = FixtureFiles();
  for (const BadCopy& bad : BadCopies(good)) {
    SCOPED_TRACE(bad.name);
    Files files = good;
    if (bad.old_text.empty() && bad.new_text.empty()) {
      if (bad.error_file.empty()) files.erase(bad.file);
    } else {
      std::string& text = files.at(bad.file);
      const size_t at = text.find(bad.old_text);
      ASSERT_NE(at, std::string::npos) << bad.old_text;
      text.replace(at, bad.old_text.size(), bad.new_text);
    }
    TempFolder root;
    WriteFiles(root.path(), files);
    try {
      ReadMiluvExperiment(root.path(), bad.experiment);
      ADD_FAILURE() << "accepted";
    } catch (const MiluvError& e) {
      const std::string& file = bad.error_file.empty() ? bad.file : bad.error_file;
      EXPECT_EQ(e.file(), root.path() + "/" + file) << e.what();
      if (bad.line >= 0) {
        EXPECT_EQ(e.line(), bad.line) << e.what();
      }
      EXPECT_EQ(e.column(), bad.column) << e.what();
      EXPECT_THAT(e.what(), HasSubstr(bad.problem));
    }
  }
}

TEST(MiluvReadTest, TheMessageNamesFileLineAndColumn) {
  EXPECT_STREQ(MiluvError("a/b.csv", 7, "std", "non-positive std 0").what(),
               "a/b.csv:7: column \"std\": non-positive std 0");
  EXPECT_STREQ(MiluvError("a/b.csv", 3, "", "unterminated quote").what(),
               "a/b.csv:3: unterminated quote");
  EXPECT_STREQ(MiluvError("a/b.csv", 0, "", "missing file").what(), "a/b.csv: missing file");
  TempFolder empty;
  EXPECT_THROW(ReadMiluvConfig(empty.path()), MiluvError);
}

// ---------------------------------------------------------------------------
// The CSV code.

TEST(CsvTest, ParsesNumbersAndListsAndRejectsTheRest) {
  const FieldLocation where{"f.csv", 2, "c"};
  EXPECT_EQ(ParseFinite(" -1.5e-3 ", where), -1.5e-3);
  EXPECT_EQ(ParseInteger("31", where), 31);
  EXPECT_THAT(ParseFiniteList("[ 0.02078531 -0.00742641 -0.36719774  0.92988098]", 4, where),
              ElementsAre(0.02078531, -0.00742641, -0.36719774, 0.92988098));
  EXPECT_THAT(ParseFiniteList("[3.2, 0.27, 1.5]", 3, where), ElementsAre(3.2, 0.27, 1.5));
  for (const char* bad : {"", "1,5", "+1", "1e999", "0x10", "1 2"}) {
    EXPECT_THROW(ParseFinite(bad, where), DataFileError) << bad;
  }
  EXPECT_THROW(ParseFinite("-inf", where), DataFileError);
  EXPECT_THROW(ParseInteger("3.0", where), DataFileError);
  for (const char* bad : {"[1, 2]", "[1,, 2, 3]", "1 2 3", "[1, 2, nan]", "[1 2 3 4]"}) {
    EXPECT_THROW(ParseFiniteList(bad, 3, where), DataFileError) << bad;
  }
}

TEST(CsvTest, FormattedDoublesReadBackExactly) {
  const FieldLocation where{"f.csv", 2, "c"};
  for (double v : {0.1, 1.0 / 3.0, -0.0, 5e-324, 2.2250738585072014e-308, 1e300, 1706982142.2295084,
                   std::numeric_limits<double>::max()}) {
    const std::string text = FormatDouble(v);
    EXPECT_EQ(ParseFinite(text, where), v) << text;
    EXPECT_EQ(std::signbit(ParseFinite(text, where)), std::signbit(v)) << text;
  }
  EXPECT_EQ(FormatDouble(0.1), "0.1");
}

TEST(CsvTest, WritesQuotedFieldsThatReadBack) {
  TempFolder folder;
  const std::string path = folder.path() + "/t.csv";
  CsvWriter writer(path, {"a", "b,c"});
  writer.WriteRow({"(10, 31)", "say \"hi\""});
  EXPECT_THROW(writer.WriteRow({"1"}), std::invalid_argument);
  writer.Close();
  CsvReader reader(path);
  ASSERT_TRUE(reader.ReadRow());
  EXPECT_EQ(reader.line(), 2);
  EXPECT_EQ(reader.Text(reader.Column("a")), "(10, 31)");
  EXPECT_EQ(reader.Text(reader.Column("b,c")), "say \"hi\"");
  EXPECT_FALSE(reader.ReadRow());
}

// ---------------------------------------------------------------------------
// The real configuration files.

TEST(MiluvConfigTest, ReadsTheRealConfiguration) {
  if (!fs::exists(kMiluvRoot + "/config")) {
    GTEST_SKIP() << "MILUV configuration not found at " << kMiluvRoot
                 << "/config; the real files cannot be read";
  }
  const MiluvConfig config = ReadMiluvConfig(kMiluvRoot);
  ASSERT_EQ(config.experiments.size(), 36u);
  EXPECT_EQ(config.experiments.front().name, "default_3_movingTriangle_0b");
  EXPECT_EQ(config.experiments.front().num_robots, 3);
  EXPECT_EQ(config.experiments.front().anchor_constellation, "0b");
  EXPECT_EQ(config.experiments.back().name, "cirObstaclesOneTag_1_static_0");
  EXPECT_EQ(config.experiments.back().num_tags_per_robot, 1);
  EXPECT_EQ(config.experiments.back().trajectory, "Static");
  std::vector<std::string> constellations;
  for (const auto& [name, anchors] : config.anchors) {
    constellations.push_back(name);
    EXPECT_EQ(anchors.size(), 6u) << name;
  }
  EXPECT_THAT(constellations, ElementsAre("0", "0b", "1", "2", "2b"));
  EXPECT_EQ(config.anchors.at("0b").at(1),
            Eigen::Vector3d(3.196878662109375, 0.2316029510498047, 1.584447998046875));
  EXPECT_EQ(config.anchors.at("2b").at(3),
            Eigen::Vector3d(-3.104307373046875, -2.783186279296875, 1.32475));
  for (const char* robot : {"ifo001", "ifo002", "ifo003"}) {
    EXPECT_EQ(config.tags.at(robot).size(), 2u) << robot;
    EXPECT_EQ(config.imu.at(robot).update_rate_hz, 200.0) << robot;
  }
  EXPECT_EQ(config.tags.size(), 3u);
  EXPECT_EQ(config.tags.at("ifo002").at(21), Eigen::Vector3d(-0.15467, 0.16972, -0.01680));
  EXPECT_EQ(config.height_bias.at("ifo003"), -0.1207);
  EXPECT_EQ(config.imu.size(), 3u);
  EXPECT_EQ(config.imu.at("ifo002").gyro_random_walk, 0.0004488771790143709);
  EXPECT_EQ(config.imu.at("ifo003").accel_noise_density, 0.005890944664511894);
}

// ---------------------------------------------------------------------------
// The 3D simulator.

Sim3dTrial ShortTrial(bool initiator_only) {
  Sim3dConfig config = Scenario3d("miluv_0b");
  config.duration_s = 3.0;
  config.ranges_initiator_only = initiator_only;
  return Simulate(config, 11, 0);
}

// The range a factor predicts at the poses (residual + measured range), the
// poses' ambient parameters in the factor's block order.
double PredictedRange(const factors::Factor& factor, const std::vector<const double*>& poses) {
  double residual = 0.0;
  EXPECT_TRUE(factor.Evaluate(poses.data(), &residual, nullptr));
  return residual + factor.measurement()(0);
}

// ... at the truth of the trial.
double PredictedAtTruth(const factors::Factor& factor, const Sim3dTrial& trial, double t) {
  std::vector<const double*> poses;
  for (const factors::BlockSpec& block : factor.blocks()) {
    poses.push_back(trial.Truth(block.key.robot, t).pose.data());
  }
  return PredictedRange(factor, poses);
}

using RangeIndex = std::map<std::tuple<double, int, int>, const MiluvRange*>;

RangeIndex IndexRanges(const MiluvExperiment& x) {
  RangeIndex index;
  for (const MiluvRange& r : x.ranges) index[{r.time, r.from_id, r.to_id}] = &r;
  return index;
}

// The range the experiment holds for a simulated one, checked against it.
void ExpectConvertedRange(const RangeIndex& index, double t, int from_id, int to_id, double range,
                          double variance, double gt_range, const std::vector<int>& heard_by) {
  const auto it = index.find({t, from_id, to_id});
  ASSERT_NE(it, index.end()) << "no range " << from_id << " -> " << to_id << " at " << t;
  const MiluvRange& r = *it->second;
  EXPECT_EQ(r.range, range);
  EXPECT_EQ(r.std, std::sqrt(variance));
  ASSERT_TRUE(r.gt_range && r.bias);
  EXPECT_NEAR(*r.gt_range, gt_range, 1e-9);
  EXPECT_EQ(*r.bias, range - *r.gt_range);
  EXPECT_EQ(r.heard_by, heard_by);
}

// Each kind of event in order, per robot, against the experiment.
void ExpectTrialData(const Sim3dTrial& trial, const MiluvExperiment& x) {
  const RangeIndex ranges = IndexRanges(x);
  std::vector<size_t> imu(3, 0), height(3, 0);
  size_t num_ranges = 0;
  for (const Sim3dEvent& event : trial.events) {
    const double t = event.time;
    if (const auto* s = std::get_if<ImuSample>(&event.data)) {
      const MiluvRobot& robot = x.robots[s->robot - 1];
      const size_t i = imu[s->robot - 1]++;
      ASSERT_LT(i, robot.imu.size());
      EXPECT_TRUE(robot.imu[i].time == t && robot.imu[i].gyro == s->gyro &&
                  robot.imu[i].accel == s->accel);
      const MiluvMocapRow& mocap = robot.mocap.at(i + 1);
      const filters::ImuState& truth = trial.Truth(s->robot, t);
      EXPECT_EQ(mocap.time, t);
      EXPECT_EQ(mocap.position, Eigen::Vector3d(truth.pose.block<3, 1>(0, 4)));
      EXPECT_LT((mocap.orientation.toRotationMatrix() - truth.pose.topLeftCorner<3, 3>()).norm(),
                1e-14);
    } else if (const auto* h = std::get_if<AltimeterReading>(&event.data)) {
      const MiluvHeightRow& row = x.robots[h->robot - 1].height.at(height[h->robot - 1]++);
      EXPECT_TRUE(row.time == t && row.range == h->height);
    } else if (const auto* a = std::get_if<AnchorRange>(&event.data)) {
      const double gt = PredictedAtTruth(MakeRangeFactor(*a, trial.config), trial, t);
      ExpectConvertedRange(ranges, t, 10 * a->robot + a->tag, a->anchor, a->range, a->variance, gt,
                           {a->robot});
      ++num_ranges;
    } else if (const auto* p = std::get_if<RangeMeasurement>(&event.data)) {
      const double gt = PredictedAtTruth(MakeRangeFactor(*p, trial.config), trial, t);
      std::vector<int> heard_by = {p->robot_i};
      if (p->heard_by_j) heard_by.push_back(p->robot_j);
      std::sort(heard_by.begin(), heard_by.end());
      ExpectConvertedRange(ranges, t, 10 * p->robot_i + p->tag_a, 10 * p->robot_j + p->tag_b,
                           p->range, p->variance, gt, heard_by);
      ++num_ranges;
    }
  }
  EXPECT_EQ(x.ranges.size(), num_ranges);
  EXPECT_GT(num_ranges, 100u);
  for (int k = 1; k <= 3; ++k) {
    const MiluvRobot& robot = x.robots[k - 1];
    EXPECT_EQ(robot.imu.size(), imu[k - 1]);
    EXPECT_EQ(robot.imu.size(), static_cast<size_t>(trial.num_steps()));
    EXPECT_EQ(robot.height.size(), height[k - 1]);
    EXPECT_GT(robot.height.size(), 20u);
    ASSERT_EQ(robot.mocap.size(), static_cast<size_t>(trial.num_steps()) + 1);
    EXPECT_EQ(robot.mocap.front().time, 0.0);
    EXPECT_EQ(robot.mocap.front().position,
              Eigen::Vector3d(trial.truth[k - 1].front().pose.block<3, 1>(0, 4)));
  }
}

TEST(MiluvSimulationTest, FromSimulationHoldsTheTrialsData) {
  const Sim3dTrial trial = ShortTrial(false);
  const Sim3dConfig& config = trial.config;
  const MiluvExperiment x = FromSimulation(trial, "sim_trial");
  EXPECT_EQ(x.info.name, "sim_trial");
  EXPECT_EQ(x.info.num_robots, 3);
  EXPECT_EQ(x.info.num_tags_per_robot, 2);
  EXPECT_EQ(x.info.num_anchors, 6);
  EXPECT_EQ(x.info.anchor_constellation, "sim");
  EXPECT_EQ(x.info.trajectory, "simulated");
  ASSERT_EQ(x.anchors.size(), 6u);
  for (int m = 0; m < 6; ++m) EXPECT_EQ(x.anchors.at(m), config.anchors[m]);
  ASSERT_EQ(x.robots.size(), 3u);
  for (int k = 1; k <= 3; ++k) {
    const MiluvRobot& robot = x.robots[k - 1];
    EXPECT_EQ(robot.id, k);
    EXPECT_EQ(robot.name, "ifo00" + std::to_string(k));
    EXPECT_EQ(robot.tags.size(), 2u);
    EXPECT_EQ(robot.tags.at(10 * k), config.tag_lever_arms[k - 1][0]);
    EXPECT_EQ(robot.tags.at(10 * k + 1), config.tag_lever_arms[k - 1][1]);
    EXPECT_EQ(robot.height_bias, config.altimeter_biases[k - 1]);
    EXPECT_EQ(robot.imu_config.gyro_noise_density, config.imu_noise.gyro_density);
    EXPECT_EQ(robot.imu_config.accel_noise_density, config.imu_noise.accel_density);
    EXPECT_EQ(robot.imu_config.gyro_random_walk, config.imu_noise.gyro_bias_walk);
    EXPECT_EQ(robot.imu_config.accel_random_walk, config.imu_noise.accel_bias_walk);
    EXPECT_EQ(robot.imu_config.update_rate_hz, config.imu_rate_hz);
  }
  EXPECT_TRUE(x.dropped_duplicates.empty());
  ExpectTrialData(trial, x);
}

TEST(MiluvSimulationTest, WrittenAndReadBackTheTrialIsTheSame) {
  for (bool initiator_only : {false, true}) {
    SCOPED_TRACE(initiator_only ? "ranges heard by the initiator only" : "ranges heard by both");
    const MiluvExperiment x = FromSimulation(ShortTrial(initiator_only), "sim_trial");
    TempFolder root;
    WriteMiluv(x, root.path());
    ExpectSameExperiment(ReadMiluvExperiment(root.path(), "sim_trial"), x);
    long in_both = 0;
    for (const MiluvRange& r : x.ranges) in_both += r.heard_by.size() == 2;
    EXPECT_EQ(in_both > 0, !initiator_only);
  }
}

TEST(MiluvSimulationTest, WriteRejectsExperimentsThatCannotReadBack) {
  const MiluvExperiment good = FromSimulation(ShortTrial(false), "sim_trial");
  const std::vector<std::pair<std::string, std::function<void(MiluvExperiment*)>>> cases = {
      {"heard by no robot", [](MiluvExperiment* x) { x->ranges[0].heard_by.clear(); }},
      {"which has neither tag",
       [](MiluvExperiment* x) {
         // Robot 1 ranges to no anchor in the scenario.
         for (MiluvRange& r : x->ranges) {
           if (x->IsAnchor(r.to_id)) r.heard_by = {1};
         }
       }},
      {"not ascending",
       [](MiluvExperiment* x) {
         for (MiluvRange& r : x->ranges) std::reverse(r.heard_by.begin(), r.heard_by.end());
       }},
      {"must have id 2", [](MiluvExperiment* x) { x->robots[1].name = "robot2"; }},
      {"num_robots", [](MiluvExperiment* x) { x->info.num_robots = 2; }},
  };
  for (const auto& [problem, spoil] : cases) {
    MiluvExperiment x = good;
    spoil(&x);
    TempFolder root;
    try {
      WriteMiluv(x, root.path());
      ADD_FAILURE() << problem << ": written";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(problem));
    }
  }
}

// ---------------------------------------------------------------------------
// The real sample: the inter-robot range factors at the motion-capture poses,
// and the NIS gate.

lie::SE3::Element Se3Pose(const MiluvMocapRow& pose) {
  lie::SE3::Element x = lie::SE3::Identity();
  x.topLeftCorner<3, 3>() = pose.orientation.normalized().toRotationMatrix();
  x.topRightCorner<3, 1>() = pose.position;
  return x;
}

// The extended pose with a velocity that the range does not depend on.
lie::SE23::Element Se23Pose(const MiluvMocapRow& pose) {
  lie::SE23::Element x = lie::SE23::Identity();
  x.topLeftCorner<3, 3>() = pose.orientation.normalized().toRotationMatrix();
  x.col(3).head<3>() = Eigen::Vector3d(0.3, -0.2, 0.1);
  x.col(4).head<3>() = pose.position;
  return x;
}

// The 3D simulator's initial covariance P_0 of one robot (Sim3dConfig's
// initial_*_std), as a trial has it.
Eigen::Matrix<double, 15, 15> SimulatorInitialCovariance() {
  Sim3dConfig config = Scenario3d("miluv_0b");
  config.duration_s = 0.01;
  return Simulate(config, 1, 0).initial_covariance;
}

struct SampleStats {
  long rows = 0;
  long inter_robot = 0;
  double max_error_se3 = 0.0;  // |predicted - gt_range|
  double max_error_se23 = 0.0;
  long gated = 0;
  long gated_within_3_sigma = 0;
  double largest_error_passed = 0.0;  // |range - gt_range| of the applied updates
};

// Both robots' true poses with P_0 each, updated with the range alone.
filters::UpdateStatus GateAtTruth(const factors::InterRobotRange<lie::SE23>& factor, int i,
                                  const lie::SE23::Element& x_i, int j,
                                  const lie::SE23::Element& x_j, double t) {
  static const Eigen::Matrix<double, 15, 15> p0 = SimulatorInitialCovariance();
  lie::CompositeState state;
  for (const auto& [robot, pose] : {std::pair{i, x_i}, std::pair{j, x_j}}) {
    state.Add<lie::SE23>(ImuPoseKey(robot), pose);
    state.Add<lie::EuclideanX>(ImuBiasKey(robot), Eigen::VectorXd::Zero(6));
  }
  Eigen::MatrixXd covariance = Eigen::MatrixXd::Zero(30, 30);
  covariance.topLeftCorner<15, 15>() = p0;
  covariance.bottomRightCorner<15, 15>() = p0;
  filters::Ekf ekf(state, covariance, t);
  return ekf.Update(factor, t).status;
}

void CheckInterRobotRow(const MiluvSampleRow& row, const MiluvConfig& miluv, SampleStats* stats) {
  const MiluvRange& r = row.range;
  const int i = r.from_id / 10, j = r.to_id / 10;
  const Eigen::Vector3d& l_a = miluv.tags.at("ifo00" + std::to_string(i)).at(r.from_id);
  const Eigen::Vector3d& l_b = miluv.tags.at("ifo00" + std::to_string(j)).at(r.to_id);
  ASSERT_TRUE(r.gt_range.has_value());
  const double error = std::abs(r.range - *r.gt_range);
  const double core_std = Sim3dConfig().inter_robot_range_noise.core_std;

  const factors::InterRobotRange<lie::SE3> se3(ImuPoseKey(i), ImuPoseKey(j), r.range,
                                               core_std * core_std, l_a, l_b);
  const lie::SE3::Element y_i = Se3Pose(row.poses.at(i)), y_j = Se3Pose(row.poses.at(j));
  const double predicted_se3 = PredictedRange(se3, {y_i.data(), y_j.data()});
  stats->max_error_se3 = std::max(stats->max_error_se3, std::abs(predicted_se3 - *r.gt_range));
  const lie::SE23::Element x_i = Se23Pose(row.poses.at(i)), x_j = Se23Pose(row.poses.at(j));
  const factors::InterRobotRange<lie::SE23> se23(ImuPoseKey(i), ImuPoseKey(j), r.range,
                                                 core_std * core_std, l_a, l_b);
  const double predicted = PredictedRange(se23, {x_i.data(), x_j.data()});
  stats->max_error_se23 = std::max(stats->max_error_se23, std::abs(predicted - *r.gt_range));
  EXPECT_NEAR(predicted, *r.gt_range, 1e-6) << "tags " << r.from_id << " -> " << r.to_id;

  const filters::UpdateStatus status = GateAtTruth(se23, i, x_i, j, x_j, r.time);
  ASSERT_NE(status, filters::UpdateStatus::kRejected);
  if (status == filters::UpdateStatus::kGated) {
    ++stats->gated;
    stats->gated_within_3_sigma += error <= 3.0 * core_std;
  } else {
    stats->largest_error_passed = std::max(stats->largest_error_passed, error);
  }
  ++stats->inter_robot;
}

TEST(MiluvSampleTest, RangeFactorsPredictTheGroundTruthAndTheGatePassesTheCore) {
  const std::string sample = kMiluvRoot + "/samples/uwb_range_30s.csv";
  if (!fs::exists(sample) || !fs::exists(kMiluvRoot + "/config")) {
    GTEST_SKIP() << "MILUV sample not found at " << sample << " (or no config folder next to it)";
  }
  const std::vector<MiluvSampleRow> rows = ReadMiluvSample(sample);
  ASSERT_EQ(rows.size(), 2599u);
  const MiluvRange& first = rows.front().range;
  EXPECT_EQ(first.time, 1706982142.2295084);
  EXPECT_EQ(first.range, 1.9721853560837);
  EXPECT_EQ(first.from_id, 10);
  EXPECT_EQ(first.to_id, 31);
  EXPECT_EQ(first.std, 0.1747644957681899);
  EXPECT_EQ(first.gt_range, 2.0226729765254388);
  EXPECT_EQ(first.bias, -0.050487620441739);
  EXPECT_TRUE(first.heard_by.empty());
  ASSERT_EQ(rows.front().poses.size(), 3u);
  const MiluvMocapRow& pose = rows.front().poses.at(1);
  EXPECT_EQ(pose.time, first.time);
  EXPECT_EQ(pose.position, Eigen::Vector3d(0.00705516, 0.10262847, 0.12905403));
  EXPECT_EQ(pose.orientation.coeffs(),
            Eigen::Vector4d(0.02078531, -0.00742641, -0.36719774, 0.92988098));  // x y z w
  EXPECT_EQ(rows.back().range.time, 1706982172.7473598);

  const MiluvConfig miluv = ReadMiluvConfig(kMiluvRoot);
  SampleStats stats;
  for (const MiluvSampleRow& row : rows) {
    ++stats.rows;
    if (row.range.to_id >= 10) CheckInterRobotRow(row, miluv, &stats);
  }
  const double core_std = Sim3dConfig().inter_robot_range_noise.core_std;
  const double rejected = static_cast<double>(stats.gated) / stats.inter_robot;
  std::cout << "[ MILUV    ] " << stats.inter_robot << " inter-robot rows of " << stats.rows
            << ": max |predicted - gt_range| = " << stats.max_error_se3 << " m (SE3), "
            << stats.max_error_se23 << " m (SE23); NIS gate (99%, P_0, core std " << core_std
            << " m) rejects " << stats.gated << " (fraction " << rejected << "), "
            << stats.gated_within_3_sigma << " of them within 3 sigma; largest |error| passed "
            << stats.largest_error_passed << " m\n";
  RecordProperty("miluv_inter_robot_rows", std::to_string(stats.inter_robot));
  RecordProperty("miluv_max_abs_error_m", std::to_string(stats.max_error_se23));
  RecordProperty("miluv_nis_rejected_fraction", std::to_string(rejected));
  EXPECT_EQ(stats.inter_robot, 1052);
  EXPECT_LT(stats.max_error_se3, 1e-6);
  EXPECT_LT(stats.max_error_se23, 1e-6);
  EXPECT_EQ(stats.gated_within_3_sigma, 0);
}

TEST(MiluvSampleTest, BadSampleFilesNameTheirColumn) {
  TempFolder folder;
  const std::string path = folder.path() + "/sample.csv";
  const std::string header = "range,from_id,to_id,r_iw_a_ifo001,q_ai_ifo001,std,timestamp\n";
  const auto error_for = [&](const std::string& text) {
    std::ofstream(path) << text;
    try {
      ReadMiluvSample(path);
    } catch (const MiluvError& e) {
      return std::make_tuple(e.line(), e.column(), std::string(e.what()));
    }
    return std::make_tuple(-1L, std::string(), std::string("accepted"));
  };
  EXPECT_EQ(std::get<2>(error_for(header + "1.5,10,0,[0 1 2],[0 0 0 1],0.1,5.0\n")), "accepted");
  EXPECT_EQ(error_for(header + "1.5,10,0,[0 1],[0 0 0 1],0.1,5.0\n"),
            std::make_tuple(2L, std::string("r_iw_a_ifo001"),
                            path + ":2: column \"r_iw_a_ifo001\": not a bracketed list of 3 "
                                   "numbers: \"[0 1]\""));
  EXPECT_EQ(std::get<1>(error_for(
                "range,from_id,to_id,r_iw_a_ifo001,std,timestamp\n1.5,10,0,[0 1 2],0.1,5.0\n")),
            "q_ai_ifo001");
  EXPECT_EQ(std::get<1>(error_for(header + "1.5,10,0,[0 1 2],[0 0 0 1],-0.1,5.0\n")), "std");
  EXPECT_THROW(ReadMiluvSample(folder.path() + "/none.csv"), MiluvError);
}

}  // namespace
}  // namespace dclipse::datasets
