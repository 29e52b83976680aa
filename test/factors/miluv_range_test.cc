// InterRobotRange against real MILUV data: for every inter-robot row of
// samples/uwb_range_30s.csv (both ids are tags of config/uwb/tags.yaml, on
// different robots), the 3D factor built from the motion-capture poses and
// the tags' lever arms must predict the devkit's gt_range to 1e-6 m.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>
#include <Eigen/Geometry>

#include "factors/inter_robot_range.h"
#include "test/factors/factor_test_util.h"

namespace dclipse::factors {
namespace {

const std::string kMiluvDir = DCLIPSE_SHARED_DIR "/datasets/miluv";

// One CSV line split at commas outside double quotes; quotes removed.
std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      fields.emplace_back();
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  return fields;
}

// "[a b c]" or "[a, b, c]" (any whitespace) -> the numbers.
std::vector<double> ParseVector(std::string text) {
  std::replace_if(
      text.begin(), text.end(), [](char c) { return c == '[' || c == ']' || c == ','; }, ' ');
  std::istringstream in(text);
  std::vector<double> values;
  double v = 0.0;
  while (in >> v) values.push_back(v);
  if (!in.eof()) ADD_FAILURE() << "cannot parse vector \"" << text << "\"";
  return values;
}

Eigen::Vector3d ParseVector3(const std::string& text) {
  const std::vector<double> v = ParseVector(text);
  EXPECT_EQ(v.size(), 3u) << text;
  return v.size() == 3 ? Eigen::Vector3d(v[0], v[1], v[2]) : Eigen::Vector3d::Constant(NAN);
}

struct Tag {
  int robot = 0;  // k of ifo00k
  Eigen::Vector3d lever_arm;
};

// tags.yaml: per robot "ifo00k", tag id -> "[x, y, z]" lever arm.
std::map<int, Tag> ReadTags(const std::string& path) {
  std::map<int, Tag> tags;
  const YAML::Node root = YAML::LoadFile(path);
  for (const auto& robot : root) {
    const std::string name = robot.first.as<std::string>();
    const int k = std::stoi(name.substr(name.size() - 1));
    for (const auto& tag : robot.second) {
      tags[std::stoi(tag.first.as<std::string>())] = {k,
                                                      ParseVector3(tag.second.as<std::string>())};
    }
  }
  return tags;
}

// The body-to-world pose of robot k in a row, as SE3 and SE23 (zero velocity).
lie::SE3::Element PoseOf(const std::vector<std::string>& row,
                         const std::map<std::string, size_t>& column, int k) {
  const std::string suffix = "ifo00" + std::to_string(k);
  const Eigen::Vector3d r = ParseVector3(row.at(column.at("r_iw_a_" + suffix)));
  const std::vector<double> q = ParseVector(row.at(column.at("q_ai_" + suffix)));
  EXPECT_EQ(q.size(), 4u);
  // Stored x y z w; Eigen's constructor takes w x y z.
  const Eigen::Quaterniond quaternion(q.at(3), q.at(0), q.at(1), q.at(2));
  lie::SE3::Element x = lie::SE3::Identity();
  x.topLeftCorner<3, 3>() = quaternion.normalized().toRotationMatrix();
  x.topRightCorner<3, 1>() = r;
  return x;
}

TEST(MiluvInterRobotRange, PredictsGroundTruthRangeFromMocapPoses) {
  const std::string csv_path = kMiluvDir + "/samples/uwb_range_30s.csv";
  const std::string tags_path = kMiluvDir + "/config/uwb/tags.yaml";
  if (!std::filesystem::exists(csv_path) || !std::filesystem::exists(tags_path)) {
    GTEST_SKIP() << "MILUV data not found at " << kMiluvDir
                 << " (expected samples/uwb_range_30s.csv and config/uwb/tags.yaml); skipping";
  }
  const std::map<int, Tag> tags = ReadTags(tags_path);
  ASSERT_EQ(tags.size(), 6u);

  std::ifstream in(csv_path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::vector<std::string> header = SplitCsvLine(line);
  std::map<std::string, size_t> column;
  for (size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
  for (const char* name : {"range", "from_id", "to_id", "gt_range"}) {
    ASSERT_TRUE(column.count(name)) << "no column " << name;
  }

  int rows = 0;
  int checked = 0;
  double max_error = 0.0;
  double max_error_se23 = 0.0;
  double sum_measurement_error = 0.0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    ++rows;
    const std::vector<std::string> row = SplitCsvLine(line);
    ASSERT_EQ(row.size(), header.size()) << "row " << rows;
    const int from = std::stoi(row[column.at("from_id")]);
    const int to = std::stoi(row[column.at("to_id")]);
    const auto a = tags.find(from);
    const auto b = tags.find(to);
    if (a == tags.end() || b == tags.end() || a->second.robot == b->second.robot) continue;
    const double range = std::stod(row[column.at("range")]);
    const double gt_range = std::stod(row[column.at("gt_range")]);

    const lie::BlockKey key_i{a->second.robot, 0};
    const lie::BlockKey key_j{b->second.robot, 0};
    const lie::SE3::Element x_i = PoseOf(row, column, a->second.robot);
    const lie::SE3::Element x_j = PoseOf(row, column, b->second.robot);

    // Predicted range = residual + measured range.
    const InterRobotRange<lie::SE3> factor(key_i, key_j, range, 0.01, a->second.lever_arm,
                                           b->second.lever_arm);
    lie::CompositeState state;
    state.Add<lie::SE3>(key_i, x_i);
    state.Add<lie::SE3>(key_j, x_j);
    const testing::Evaluation e = testing::EvaluateAt(factor, state);
    ASSERT_TRUE(e.ok) << "row " << rows;
    const double predicted = e.residual(0) + range;
    max_error = std::max(max_error, std::abs(predicted - gt_range));
    EXPECT_NEAR(predicted, gt_range, 1e-6) << "row " << rows << ": tags " << from << " -> " << to;
    sum_measurement_error += range - gt_range;

    // The extended pose gives the same prediction (velocity unused).
    const InterRobotRange<lie::SE23> extended(key_i, key_j, range, 0.01, a->second.lever_arm,
                                              b->second.lever_arm);
    lie::CompositeState state23;
    for (const auto& [key, x] : {std::pair{key_i, x_i}, std::pair{key_j, x_j}}) {
      lie::SE23::Element y = lie::SE23::Identity();
      y.topLeftCorner<3, 3>() = x.topLeftCorner<3, 3>();
      y.col(3).head<3>() = Eigen::Vector3d(0.3, -0.2, 0.1);
      y.col(4).head<3>() = x.topRightCorner<3, 1>();
      state23.Add<lie::SE23>(key, y);
    }
    const testing::Evaluation e23 = testing::EvaluateAt(extended, state23);
    ASSERT_TRUE(e23.ok);
    max_error_se23 = std::max(max_error_se23, std::abs(e23.residual(0) + range - gt_range));
    ++checked;
  }
  std::cout << "[ MILUV    ] " << checked << " inter-robot rows of " << rows
            << " checked; max |predicted - gt_range| = " << max_error << " m (SE3), "
            << max_error_se23
            << " m (SE23); mean range - gt_range = " << sum_measurement_error / std::max(checked, 1)
            << " m\n";
  RecordProperty("miluv_rows_checked", checked);
  RecordProperty("miluv_max_abs_error_m", std::to_string(max_error));
  EXPECT_GT(checked, 1000);
  EXPECT_LT(max_error, 1e-6);
  EXPECT_LT(max_error_se23, 1e-6);
}

}  // namespace
}  // namespace dclipse::factors
