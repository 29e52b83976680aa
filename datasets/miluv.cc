#include "datasets/miluv.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <system_error>
#include <tuple>
#include <utility>
#include <variant>

#include <yaml-cpp/yaml.h>

namespace dclipse::datasets {
namespace {

namespace fs = std::filesystem;

constexpr char kExperimentsFile[] = "config/experiments.csv";
constexpr char kAnchorsFile[] = "config/uwb/anchors.yaml";
constexpr char kTagsFile[] = "config/uwb/tags.yaml";
constexpr char kHeightBiasFile[] = "config/height/bias.yaml";
constexpr char kImuConfigDir[] = "config/imu";

constexpr char kImuFile[] = "imu_px4.csv";
constexpr char kHeightFile[] = "height.csv";
constexpr char kMocapFile[] = "mocap.csv";
constexpr char kUwbFile[] = "uwb_range.csv";

// Column names of the data files (the devkit's).
constexpr char kTimestamp[] = "timestamp";
constexpr char kGyro[] = "angular_velocity.";
constexpr char kAccel[] = "linear_acceleration.";
constexpr char kHeight[] = "range";
constexpr char kPosition[] = "pose.position.";
constexpr char kOrientation[] = "pose.orientation.";
constexpr char kRange[] = "range";
constexpr char kFromId[] = "from_id";
constexpr char kToId[] = "to_id";
constexpr char kStd[] = "std";
constexpr char kGtRange[] = "gt_range";
constexpr char kBias[] = "bias";
// The sample's pose columns: prefix + robot name.
constexpr char kSamplePosition[] = "r_iw_a_";
constexpr char kSampleOrientation[] = "q_ai_";
constexpr char kRobotPrefix[] = "ifo00";

std::string RobotName(int k) { return kRobotPrefix + std::to_string(k); }

std::string ImuConfigFile(const std::string& robot) {
  return std::string(kImuConfigDir) + "/" + robot + "/px4_imu.yaml";
}

std::string DataFile(const std::string& experiment, const std::string& robot,
                     const std::string& file) {
  return "data/" + experiment + "/" + robot + "/" + file;
}

std::string Under(const std::string& root, const std::string& relative) {
  return (fs::path(root) / relative).string();
}

template <class Map>
const typename Map::mapped_type& EntryOf(const Map& map, const std::string& key,
                                         const std::string& file) {
  const auto it = map.find(key);
  if (it == map.end()) {
    throw MiluvError(file, 0, key, "no entry \"" + key + "\", which the experiment needs");
  }
  return it->second;
}

// ---------------------------------------------------------------------------
// The configuration's YAML files.

long LineOf(const YAML::Mark& mark) { return mark.is_null() ? 0 : mark.line + 1; }

FieldLocation WhereIn(const std::string& path, const YAML::Node& node,
                      const std::string& key_path) {
  return {path, LineOf(node.Mark()), key_path};
}

[[noreturn]] void FailAt(const std::string& path, const YAML::Node& node,
                         const std::string& key_path, const std::string& problem) {
  throw MiluvError(path, LineOf(node.Mark()), key_path, problem);
}

YAML::Node LoadYaml(const std::string& path) {
  if (!fs::is_regular_file(path)) throw MiluvError(path, 0, "", "missing file");
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw MiluvError(path, LineOf(e.mark), "", "not YAML: " + e.msg);
  }
}

struct YamlEntry {
  std::string key;
  YAML::Node value;
  std::string key_path;  // "parent/key"
};

// A map's entries; MiluvError unless the node is a map with plain keys.
std::vector<YamlEntry> MapEntries(const std::string& path, const YAML::Node& node,
                                  const std::string& key_path) {
  if (!node.IsMap()) FailAt(path, node, key_path, "expected a map");
  std::vector<YamlEntry> entries;
  for (const auto& entry : node) {
    if (!entry.first.IsScalar()) FailAt(path, entry.first, key_path, "a key that is not a name");
    const std::string key = entry.first.Scalar();
    entries.push_back({key, entry.second, key_path.empty() ? key : key_path + "/" + key});
  }
  return entries;
}

const std::string& ScalarText(const std::string& path, const YAML::Node& node,
                              const std::string& key_path) {
  if (!node.IsScalar()) FailAt(path, node, key_path, "expected a value");
  return node.Scalar();
}

double YamlNumber(const std::string& path, const YAML::Node& node, const std::string& key_path) {
  return ParseFinite(ScalarText(path, node, key_path), WhereIn(path, node, key_path));
}

Eigen::Vector3d YamlVector3(const std::string& path, const YAML::Node& node,
                            const std::string& key_path) {
  const std::vector<double> v =
      ParseFiniteList(ScalarText(path, node, key_path), 3, WhereIn(path, node, key_path));
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

// anchors.yaml and tags.yaml: name -> id -> "[x, y, z]".
std::map<std::string, std::map<int, Eigen::Vector3d>> ReadIdVectors(const std::string& path) {
  std::map<std::string, std::map<int, Eigen::Vector3d>> groups;
  for (const YamlEntry& group : MapEntries(path, LoadYaml(path), "")) {
    std::map<int, Eigen::Vector3d>& vectors = groups[group.key];
    for (const YamlEntry& entry : MapEntries(path, group.value, group.key_path)) {
      const FieldLocation where = WhereIn(path, entry.value, entry.key_path);
      const long id = ParseInteger(entry.key, where);
      if (id < 0 || id > std::numeric_limits<int>::max()) {
        throw MiluvError(where.file, where.line, where.column, "an id must be >= 0");
      }
      vectors[static_cast<int>(id)] = YamlVector3(path, entry.value, entry.key_path);
    }
  }
  return groups;
}

// bias.yaml: robot -> "bias".
std::map<std::string, double> ReadHeightBiases(const std::string& path) {
  std::map<std::string, double> biases;
  for (const YamlEntry& robot : MapEntries(path, LoadYaml(path), "")) {
    biases[robot.key] = YamlNumber(path, robot.value, robot.key_path);
  }
  return biases;
}

// px4_imu.yaml's entries: a density or random walk (>= 0), or the rate (> 0).
struct ImuEntry {
  const char* key;
  double MiluvImuConfig::*field;
  bool positive;
};
constexpr ImuEntry kImuEntries[] = {
    {"accelerometer_noise_density", &MiluvImuConfig::accel_noise_density, false},
    {"accelerometer_random_walk", &MiluvImuConfig::accel_random_walk, false},
    {"gyroscope_noise_density", &MiluvImuConfig::gyro_noise_density, false},
    {"gyroscope_random_walk", &MiluvImuConfig::gyro_random_walk, false},
    {"update_rate", &MiluvImuConfig::update_rate_hz, true}};

MiluvImuConfig ReadImuConfig(const std::string& path) {
  const YAML::Node root = LoadYaml(path);
  if (!root.IsMap()) FailAt(path, root, "", "expected a map");
  MiluvImuConfig config;
  for (const ImuEntry& entry : kImuEntries) {
    const YAML::Node node = root[entry.key];
    if (!node) throw MiluvError(path, 0, entry.key, "missing entry");
    const double value = YamlNumber(path, node, entry.key);
    if (entry.positive ? !(value > 0.0) : !(value >= 0.0)) {
      FailAt(path, node, entry.key, entry.positive ? "must be > 0" : "must be >= 0");
    }
    config.*entry.field = value;
  }
  return config;
}

int CountAt(const CsvReader& csv, int column, int minimum) {
  const long n = csv.Integer(column);
  if (n < minimum || n > std::numeric_limits<int>::max()) {
    csv.Fail(column, "must be an integer >= " + std::to_string(minimum));
  }
  return static_cast<int>(n);
}

std::vector<MiluvExperimentInfo> ReadExperiments(const std::string& path) {
  CsvReader csv(path);
  const int name = csv.Column("experiment");
  const int num_robots = csv.Column("num_robots");
  const int num_tags = csv.Column("num_tags_per_robot");
  const int num_anchors = csv.Column("num_anchors");
  const int constellation = csv.Column("anchor_constellation");
  const int trajectory = csv.Column("trajectory");
  std::vector<MiluvExperimentInfo> experiments;
  while (csv.ReadRow()) {
    experiments.push_back({csv.Text(name), CountAt(csv, num_robots, 1), CountAt(csv, num_tags, 1),
                           CountAt(csv, num_anchors, 0), csv.Text(constellation),
                           csv.Text(trajectory)});
  }
  return experiments;
}

// ---------------------------------------------------------------------------
// The data files.

std::array<int, 3> AxisColumns(const CsvReader& csv, const std::string& prefix) {
  return {csv.Column(prefix + "x"), csv.Column(prefix + "y"), csv.Column(prefix + "z")};
}

Eigen::Vector3d VectorAt(const CsvReader& csv, const std::array<int, 3>& columns) {
  return Eigen::Vector3d(csv.Number(columns[0]), csv.Number(columns[1]), csv.Number(columns[2]));
}

std::vector<MiluvImuRow> ReadImu(const std::string& path) {
  CsvReader csv(path);
  const int time = csv.Column(kTimestamp);
  const std::array<int, 3> gyro = AxisColumns(csv, kGyro);
  const std::array<int, 3> accel = AxisColumns(csv, kAccel);
  std::vector<MiluvImuRow> rows;
  while (csv.ReadRow()) {
    rows.push_back({csv.Number(time), VectorAt(csv, gyro), VectorAt(csv, accel)});
  }
  return rows;
}

std::vector<MiluvHeightRow> ReadHeight(const std::string& path) {
  CsvReader csv(path);
  const int time = csv.Column(kTimestamp);
  const int height = csv.Column(kHeight);
  std::vector<MiluvHeightRow> rows;
  while (csv.ReadRow()) rows.push_back({csv.Number(time), csv.Number(height)});
  return rows;
}

// The quaternion (w, x, y, z) of a row as stored (not normalized, so that a
// written experiment reads back exactly; its users normalize it), or the
// row's error naming `column` if it is too short to be a rotation's. Real
// files have non-unit ones: the devkit's sample has one of norm 0.556
// (uwb_range_30s.csv, line 1147) whose normalized rotation reproduces the
// row's gt_range.
Eigen::Quaterniond Quaternion(const CsvReader& csv, int column, double w, double x, double y,
                              double z) {
  const Eigen::Quaterniond q(w, x, y, z);
  if (!(q.norm() > 0.1)) {
    csv.Fail(column, "quaternion of norm " + std::to_string(q.norm()) + ", not a rotation");
  }
  return q;
}

std::vector<MiluvMocapRow> ReadMocap(const std::string& path) {
  CsvReader csv(path);
  const int time = csv.Column(kTimestamp);
  const std::array<int, 3> position = AxisColumns(csv, kPosition);
  const std::array<int, 3> xyz = AxisColumns(csv, kOrientation);
  const int w = csv.Column(std::string(kOrientation) + "w");
  std::vector<MiluvMocapRow> rows;
  while (csv.ReadRow()) {
    const Eigen::Vector3d v = VectorAt(csv, xyz);
    rows.push_back({csv.Number(time), VectorAt(csv, position),
                    Quaternion(csv, w, csv.Number(w), v.x(), v.y(), v.z())});
  }
  return rows;
}

// Sorts the rows (stably) by `less`, drops each row `same` as the one before
// and returns how many were dropped.
template <class Row, class Less, class Same>
long SortAndDropDuplicates(std::vector<Row>* rows, Less less, Same same) {
  std::stable_sort(rows->begin(), rows->end(), less);
  const auto end = std::unique(rows->begin(), rows->end(), same);
  const long dropped = static_cast<long>(rows->end() - end);
  rows->erase(end, rows->end());
  return dropped;
}

template <class Row>
long SortByTimestamp(std::vector<Row>* rows) {
  return SortAndDropDuplicates(
      rows, [](const Row& a, const Row& b) { return a.time < b.time; },
      [](const Row& a, const Row& b) { return a.time == b.time; });
}

// The columns of a range: uwb_range.csv's and the sample's.
class RangeColumns {
 public:
  explicit RangeColumns(const CsvReader& csv)
      : time_(csv.Column(kTimestamp)),
        range_(csv.Column(kRange)),
        from_id_(csv.Column(kFromId)),
        to_id_(csv.Column(kToId)),
        std_(csv.Column(kStd)),
        gt_range_(csv.HasColumn(kGtRange) ? csv.Column(kGtRange) : -1),
        bias_(csv.HasColumn(kBias) ? csv.Column(kBias) : -1) {}

  int from_id() const { return from_id_; }
  int to_id() const { return to_id_; }

  // The current row's range (heard_by empty, ids not checked).
  MiluvRange Parse(const CsvReader& csv) const {
    MiluvRange range;
    range.time = csv.Number(time_);
    range.range = csv.Number(range_);
    range.from_id = Id(csv, from_id_);
    range.to_id = Id(csv, to_id_);
    range.std = csv.Number(std_);
    if (!(range.std > 0.0)) csv.Fail(std_, "non-positive std " + csv.Text(std_));
    range.gt_range = Optional(csv, gt_range_);
    range.bias = Optional(csv, bias_);
    return range;
  }

 private:
  static int Id(const CsvReader& csv, int column) {
    const long id = csv.Integer(column);
    if (id < std::numeric_limits<int>::min() || id > std::numeric_limits<int>::max()) {
      csv.Fail(column, "id out of range");
    }
    return static_cast<int>(id);
  }

  // No value if the file has no such column or the field is empty.
  static std::optional<double> Optional(const CsvReader& csv, int column) {
    if (column < 0 || csv.Text(column).empty()) return std::nullopt;
    return csv.Number(column);
  }

  int time_, range_, from_id_, to_id_, std_, gt_range_, bias_;
};

// A range row of uwb_range.csv must start at a tag, end at another robot's
// tag or at an anchor, and involve the robot whose file has it.
void CheckIds(const CsvReader& csv, const RangeColumns& columns, const MiluvRange& range,
              const MiluvExperiment& experiment, int robot) {
  const int from_robot = experiment.RobotOfTag(range.from_id);
  const int to_robot = experiment.RobotOfTag(range.to_id);
  const std::string from = std::to_string(range.from_id), to = std::to_string(range.to_id);
  if (from_robot == 0) {
    if (!experiment.IsAnchor(range.from_id)) csv.Fail(columns.from_id(), "unknown tag id " + from);
    csv.Fail(columns.from_id(), experiment.IsAnchor(range.to_id)
                                    ? "a range between two anchors, " + from + " and " + to
                                    : "anchor " + from + " is not a tag");
  }
  if (to_robot == 0 && !experiment.IsAnchor(range.to_id)) {
    csv.Fail(columns.to_id(), "unknown tag or anchor id " + to);
  }
  if (to_robot == from_robot) {
    csv.Fail(columns.to_id(),
             "tags " + from + " and " + to + " are both on " + RobotName(from_robot));
  }
  if (from_robot != robot && to_robot != robot) {
    csv.Fail(columns.from_id(), "neither " + from + " nor " + to + " is a tag of " +
                                    RobotName(robot) + ", whose file this is");
  }
}

struct UwbRow {
  MiluvRange range;
  long line = 0;
};

// Robot k's uwb_range.csv, its ids checked against the experiment.
std::vector<UwbRow> ReadUwbRanges(const std::string& path, const MiluvExperiment& experiment,
                                  int robot) {
  CsvReader csv(path);
  const RangeColumns columns(csv);
  std::vector<UwbRow> rows;
  while (csv.ReadRow()) {
    rows.push_back({columns.Parse(csv), csv.line()});
    CheckIds(csv, columns, rows.back().range, experiment, robot);
  }
  return rows;
}

long DropDuplicateRanges(std::vector<UwbRow>* rows) {
  const auto key = [](const UwbRow& row) {
    return std::make_tuple(row.range.time, row.range.from_id, row.range.to_id);
  };
  return SortAndDropDuplicates(
      rows, [&](const UwbRow& a, const UwbRow& b) { return key(a) < key(b); },
      [&](const UwbRow& a, const UwbRow& b) { return key(a) == key(b); });
}

// The identity of a range across files, and the experiment's order.
using RangeKey = std::tuple<double, int, int, double>;  // time, from_id, to_id, range
RangeKey KeyOf(const MiluvRange& r) { return {r.time, r.from_id, r.to_id, r.range}; }
bool RangeBefore(const MiluvRange& a, const MiluvRange& b) { return KeyOf(a) < KeyOf(b); }

std::string OptionalField(const std::optional<double>& value) {
  return value ? FormatDouble(*value) : std::string();
}

// A copy of a range held from another robot's file must have its values.
void RequireSameCopy(const MiluvRange& held, const UwbRow& copy, const std::string& path) {
  const auto fail = [&](const char* column, const std::string& held_value) {
    throw MiluvError(path, copy.line, column,
                     "differs from the copy of this range in " + RobotName(held.heard_by.front()) +
                         "'s " + kUwbFile + " (\"" + held_value + "\")");
  };
  if (copy.range.std != held.std) fail(kStd, FormatDouble(held.std));
  if (copy.range.gt_range != held.gt_range) fail(kGtRange, OptionalField(held.gt_range));
  if (copy.range.bias != held.bias) fail(kBias, OptionalField(held.bias));
}

// Adds robot k's rows to the ranges: a row another robot's file had gains k
// in its heard_by.
void MergeRanges(const std::vector<UwbRow>& rows, const std::string& path, int robot,
                 std::map<RangeKey, size_t>* index, std::vector<MiluvRange>* ranges) {
  for (const UwbRow& row : rows) {
    const auto [it, added] = index->emplace(KeyOf(row.range), ranges->size());
    if (added) {
      ranges->push_back(row.range);
      ranges->back().heard_by = {robot};
    } else {
      MiluvRange& held = (*ranges)[it->second];
      RequireSameCopy(held, row, path);
      held.heard_by.push_back(robot);
    }
  }
}

MiluvRobot ConfiguredRobot(const MiluvConfig& config, const std::string& root, int k) {
  MiluvRobot robot;
  robot.id = k;
  robot.name = RobotName(k);
  robot.tags = EntryOf(config.tags, robot.name, Under(root, kTagsFile));
  robot.height_bias = EntryOf(config.height_bias, robot.name, Under(root, kHeightBiasFile));
  const auto imu = config.imu.find(robot.name);
  if (imu == config.imu.end()) {
    throw MiluvError(Under(root, ImuConfigFile(robot.name)), 0, "", "missing file");
  }
  robot.imu_config = imu->second;
  return robot;
}

// Every tag id of the experiment's robots is one robot's and no anchor's.
void RequireDistinctIds(const MiluvExperiment& experiment, const std::string& tags_file) {
  for (const MiluvRobot& robot : experiment.robots) {
    for (const auto& [id, lever_arm] : robot.tags) {
      const std::string key = robot.name + "/" + std::to_string(id);
      if (experiment.IsAnchor(id)) throw MiluvError(tags_file, 0, key, "tag id is an anchor's");
      if (experiment.RobotOfTag(id) != robot.id) {
        throw MiluvError(tags_file, 0, key,
                         "tag id is also " + RobotName(experiment.RobotOfTag(id)) + "'s");
      }
    }
  }
}

// Reads robot k's data files into it and its ranges into the experiment.
void ReadRobotFiles(const std::string& root, MiluvRobot* robot, MiluvExperiment* experiment,
                    std::map<RangeKey, size_t>* range_index) {
  const auto count = [&](const std::string& file, long dropped) {
    if (dropped > 0) experiment->dropped_duplicates[file] = dropped;
  };
  const auto relative = [&](const char* file) {
    return DataFile(experiment->info.name, robot->name, file);
  };
  robot->imu = ReadImu(Under(root, relative(kImuFile)));
  count(relative(kImuFile), SortByTimestamp(&robot->imu));
  robot->height = ReadHeight(Under(root, relative(kHeightFile)));
  count(relative(kHeightFile), SortByTimestamp(&robot->height));
  robot->mocap = ReadMocap(Under(root, relative(kMocapFile)));
  count(relative(kMocapFile), SortByTimestamp(&robot->mocap));
  const std::string uwb_path = Under(root, relative(kUwbFile));
  std::vector<UwbRow> rows = ReadUwbRanges(uwb_path, *experiment, robot->id);
  count(relative(kUwbFile), DropDuplicateRanges(&rows));
  MergeRanges(rows, uwb_path, robot->id, range_index, &experiment->ranges);
}

// ---------------------------------------------------------------------------
// Writing.

std::vector<std::string> AxisNames(const std::string& prefix, const std::string& axes) {
  std::vector<std::string> names;
  for (char axis : axes) names.push_back(prefix + axis);
  return names;
}

// `first` followed by every name of `more`.
std::vector<std::string> Concat(std::vector<std::string> first,
                                const std::vector<std::vector<std::string>>& more) {
  for (const std::vector<std::string>& names : more) {
    first.insert(first.end(), names.begin(), names.end());
  }
  return first;
}

std::vector<std::string> Formatted(std::vector<double> values) {
  std::vector<std::string> fields;
  for (double v : values) fields.push_back(FormatDouble(v));
  return fields;
}

std::string BracketedVector(const Eigen::Vector3d& v) {
  return "[" + FormatDouble(v.x()) + ", " + FormatDouble(v.y()) + ", " + FormatDouble(v.z()) + "]";
}

void WriteYaml(const std::string& path, const YAML::Emitter& yaml) {
  if (!yaml.good()) throw MiluvError(path, 0, "", "cannot emit YAML: " + yaml.GetLastError());
  std::ofstream out(path, std::ios::trunc);
  out << yaml.c_str() << '\n';
  out.close();
  if (out.fail()) throw MiluvError(path, 0, "", "writing failed");
}

void CreateFolder(const fs::path& folder) {
  std::error_code error;
  fs::create_directories(folder, error);
  if (error) {
    throw MiluvError(folder.string(), 0, "", "cannot create the folder: " + error.message());
  }
}

// name -> id -> "[x, y, z]", as anchors.yaml and tags.yaml.
void WriteIdVectors(const std::string& path,
                    const std::map<std::string, const std::map<int, Eigen::Vector3d>*>& groups) {
  YAML::Emitter yaml;
  yaml << YAML::BeginMap;
  for (const auto& [name, vectors] : groups) {
    yaml << YAML::Key << YAML::DoubleQuoted << name << YAML::Value << YAML::BeginMap;
    for (const auto& [id, v] : *vectors) {
      yaml << YAML::Key << YAML::DoubleQuoted << std::to_string(id) << YAML::Value
           << YAML::DoubleQuoted << BracketedVector(v);
    }
    yaml << YAML::EndMap;
  }
  yaml << YAML::EndMap;
  WriteYaml(path, yaml);
}

void WriteImuConfig(const std::string& path, const MiluvImuConfig& config) {
  YAML::Emitter yaml;
  yaml << YAML::BeginMap;
  for (const ImuEntry& entry : kImuEntries) {
    yaml << YAML::Key << entry.key << YAML::Value << FormatDouble(config.*entry.field);
  }
  yaml << YAML::EndMap;
  WriteYaml(path, yaml);
}

void WriteConfig(const MiluvExperiment& experiment, const std::string& root) {
  CreateFolder(Under(root, "config/uwb"));
  CreateFolder(Under(root, "config/height"));
  const MiluvExperimentInfo& info = experiment.info;
  CsvWriter experiments(Under(root, kExperimentsFile),
                        {"experiment", "num_robots", "num_tags_per_robot", "num_anchors",
                         "anchor_constellation", "trajectory"});
  experiments.WriteRow({info.name, std::to_string(info.num_robots),
                        std::to_string(info.num_tags_per_robot), std::to_string(info.num_anchors),
                        info.anchor_constellation, info.trajectory});
  experiments.Close();
  WriteIdVectors(Under(root, kAnchorsFile), {{info.anchor_constellation, &experiment.anchors}});
  std::map<std::string, const std::map<int, Eigen::Vector3d>*> tags;
  YAML::Emitter biases;
  biases << YAML::BeginMap;
  for (const MiluvRobot& robot : experiment.robots) {
    tags[robot.name] = &robot.tags;
    biases << YAML::Key << robot.name << YAML::Value << YAML::DoubleQuoted
           << FormatDouble(robot.height_bias);
    CreateFolder(Under(root, std::string(kImuConfigDir) + "/" + robot.name));
    WriteImuConfig(Under(root, ImuConfigFile(robot.name)), robot.imu_config);
  }
  biases << YAML::EndMap;
  WriteIdVectors(Under(root, kTagsFile), tags);
  WriteYaml(Under(root, kHeightBiasFile), biases);
}

void WriteRobotFiles(const MiluvExperiment& experiment, const MiluvRobot& robot,
                     const std::string& root) {
  const auto path = [&](const char* file) {
    return Under(root, DataFile(experiment.info.name, robot.name, file));
  };
  CreateFolder(fs::path(path(kImuFile)).parent_path());
  CsvWriter imu(path(kImuFile),
                Concat({kTimestamp}, {AxisNames(kGyro, "xyz"), AxisNames(kAccel, "xyz")}));
  for (const MiluvImuRow& row : robot.imu) {
    imu.WriteRow(Formatted({row.time, row.gyro.x(), row.gyro.y(), row.gyro.z(), row.accel.x(),
                            row.accel.y(), row.accel.z()}));
  }
  imu.Close();
  CsvWriter height(path(kHeightFile), {kTimestamp, kHeight});
  for (const MiluvHeightRow& row : robot.height) height.WriteRow(Formatted({row.time, row.range}));
  height.Close();
  CsvWriter mocap(path(kMocapFile), Concat({kTimestamp}, {AxisNames(kPosition, "xyz"),
                                                          AxisNames(kOrientation, "xyzw")}));
  for (const MiluvMocapRow& row : robot.mocap) {
    const Eigen::Quaterniond& q = row.orientation;
    mocap.WriteRow(Formatted({row.time, row.position.x(), row.position.y(), row.position.z(), q.x(),
                              q.y(), q.z(), q.w()}));
  }
  mocap.Close();
  CsvWriter uwb(path(kUwbFile), {kTimestamp, kRange, kFromId, kToId, kStd, kGtRange, kBias});
  for (const MiluvRange& r : experiment.ranges) {
    if (std::find(r.heard_by.begin(), r.heard_by.end(), robot.id) == r.heard_by.end()) continue;
    uwb.WriteRow({FormatDouble(r.time), FormatDouble(r.range), std::to_string(r.from_id),
                  std::to_string(r.to_id), FormatDouble(r.std), OptionalField(r.gt_range),
                  OptionalField(r.bias)});
  }
  uwb.Close();
}

void RequireWritable(const MiluvExperiment& experiment) {
  const auto reject = [](const std::string& why) {
    throw std::invalid_argument("WriteMiluv: " + why);
  };
  if (experiment.info.num_robots != static_cast<int>(experiment.robots.size())) {
    reject("info.num_robots is not the number of robots");
  }
  for (size_t i = 0; i < experiment.robots.size(); ++i) {
    const int k = static_cast<int>(i) + 1;
    if (experiment.robots[i].id != k || experiment.robots[i].name != RobotName(k)) {
      reject("robot " + std::to_string(k) + " must have id " + std::to_string(k) + " and name " +
             RobotName(k));
    }
  }
  for (const MiluvRange& range : experiment.ranges) {
    const auto which = [&] {
      return "the range at t = " + FormatDouble(range.time) + " from " +
             std::to_string(range.from_id) + " to " + std::to_string(range.to_id);
    };
    if (range.heard_by.empty()) reject(which() + " is heard by no robot");
    for (size_t i = 0; i < range.heard_by.size(); ++i) {
      const int k = range.heard_by[i];
      if (i > 0 && k <= range.heard_by[i - 1]) reject(which() + ": heard_by is not ascending");
      if (experiment.RobotOfTag(range.from_id) != k && experiment.RobotOfTag(range.to_id) != k) {
        reject(which() + " is heard by robot " + std::to_string(k) + ", which has neither tag");
      }
    }
  }
}

// ---------------------------------------------------------------------------
// The 3D simulator.

MiluvMocapRow MocapRow(double time, const filters::ImuState& truth) {
  const Eigen::Matrix3d rotation = truth.pose.topLeftCorner<3, 3>();
  return {time, truth.pose.block<3, 1>(0, 4), Eigen::Quaterniond(rotation)};
}

Eigen::Vector3d TagPosition(const Sim3dTrial& trial, int robot, int tag, double time) {
  const lie::SE23::Element& pose = trial.Truth(robot, time).pose;
  return pose.block<3, 1>(0, 4) +
         pose.topLeftCorner<3, 3>() * trial.config.tag_lever_arms.at(robot - 1).at(tag);
}

int TagId(int robot, int tag) { return 10 * robot + tag; }

MiluvRange SimulatedRange(double time, double range, double variance, int from_id, int to_id,
                          double gt_range, std::vector<int> heard_by) {
  std::sort(heard_by.begin(), heard_by.end());
  return {time,
          range,
          from_id,
          to_id,
          std::sqrt(variance),
          gt_range,
          range - gt_range,
          std::move(heard_by)};
}

MiluvRobot SimulatedRobot(const Sim3dTrial& trial, int k) {
  const Sim3dConfig& config = trial.config;
  MiluvRobot robot;
  robot.id = k;
  robot.name = RobotName(k);
  for (int tag = 0; tag < 2; ++tag) {
    robot.tags[TagId(k, tag)] = config.tag_lever_arms.at(k - 1).at(tag);
  }
  robot.height_bias = config.altimeter_biases.at(k - 1);
  robot.imu_config = {config.imu_noise.gyro_density, config.imu_noise.accel_density,
                      config.imu_noise.gyro_bias_walk, config.imu_noise.accel_bias_walk,
                      config.imu_rate_hz};
  robot.mocap.push_back(MocapRow(0.0, trial.Truth(k, 0.0)));
  return robot;
}

// Adds one event's data (exchange slots have no MILUV counterpart).
void AddSimulatedEvent(const Sim3dTrial& trial, const Sim3dEvent& event,
                       MiluvExperiment* experiment) {
  const double t = event.time;
  if (const auto* imu = std::get_if<ImuSample>(&event.data)) {
    MiluvRobot& robot = experiment->robots.at(imu->robot - 1);
    robot.imu.push_back({t, imu->gyro, imu->accel});
    robot.mocap.push_back(MocapRow(t, trial.Truth(imu->robot, t)));
  } else if (const auto* reading = std::get_if<AltimeterReading>(&event.data)) {
    experiment->robots.at(reading->robot - 1).height.push_back({t, reading->height});
  } else if (const auto* anchor = std::get_if<AnchorRange>(&event.data)) {
    const Eigen::Vector3d& anchor_position = trial.config.anchors.at(anchor->anchor);
    const double gt = (TagPosition(trial, anchor->robot, anchor->tag, t) - anchor_position).norm();
    experiment->ranges.push_back(SimulatedRange(t, anchor->range, anchor->variance,
                                                TagId(anchor->robot, anchor->tag), anchor->anchor,
                                                gt, {anchor->robot}));
  } else if (const auto* pair = std::get_if<RangeMeasurement>(&event.data)) {
    const double gt = (TagPosition(trial, pair->robot_i, pair->tag_a, t) -
                       TagPosition(trial, pair->robot_j, pair->tag_b, t))
                          .norm();
    std::vector<int> heard_by = {pair->robot_i};
    if (pair->heard_by_j) heard_by.push_back(pair->robot_j);
    experiment->ranges.push_back(SimulatedRange(t, pair->range, pair->variance,
                                                TagId(pair->robot_i, pair->tag_a),
                                                TagId(pair->robot_j, pair->tag_b), gt, heard_by));
  }
}

// ---------------------------------------------------------------------------
// The sample.

struct PoseColumns {
  int robot = 0;
  int position = 0;
  int orientation = 0;
};

// Every robot whose r_iw_a_ifo00k column the header has, with its
// q_ai_ifo00k column.
std::vector<PoseColumns> SamplePoseColumns(const CsvReader& csv) {
  std::vector<PoseColumns> robots;
  const std::string position_prefix = kSamplePosition;
  for (const std::string& column : csv.header()) {
    if (column.compare(0, position_prefix.size(), position_prefix) != 0) continue;
    const std::string robot = column.substr(position_prefix.size());
    const FieldLocation where{csv.path(), 1, column};
    if (robot.compare(0, std::char_traits<char>::length(kRobotPrefix), kRobotPrefix) != 0) {
      throw MiluvError(where.file, where.line, where.column, "names no robot ifo00k");
    }
    const long k = ParseInteger(robot.substr(std::char_traits<char>::length(kRobotPrefix)), where);
    robots.push_back(
        {static_cast<int>(k), csv.Column(column), csv.Column(kSampleOrientation + robot)});
  }
  return robots;
}

}  // namespace

int MiluvExperiment::RobotOfTag(int tag_id) const {
  for (const MiluvRobot& robot : robots) {
    if (robot.tags.count(tag_id) > 0) return robot.id;
  }
  return 0;
}

MiluvConfig ReadMiluvConfig(const std::string& root) {
  MiluvConfig config;
  config.experiments = ReadExperiments(Under(root, kExperimentsFile));
  config.anchors = ReadIdVectors(Under(root, kAnchorsFile));
  config.tags = ReadIdVectors(Under(root, kTagsFile));
  config.height_bias = ReadHeightBiases(Under(root, kHeightBiasFile));
  const fs::path imu_folder = Under(root, kImuConfigDir);
  if (fs::is_directory(imu_folder)) {
    for (const fs::directory_entry& entry : fs::directory_iterator(imu_folder)) {
      const std::string robot = entry.path().filename().string();
      const std::string file = Under(root, ImuConfigFile(robot));
      if (fs::is_regular_file(file)) config.imu[robot] = ReadImuConfig(file);
    }
  }
  return config;
}

MiluvExperiment ReadMiluvExperiment(const std::string& root, const std::string& experiment_name) {
  const MiluvConfig config = ReadMiluvConfig(root);
  MiluvExperiment experiment;
  const auto info = std::find_if(
      config.experiments.begin(), config.experiments.end(),
      [&](const MiluvExperimentInfo& candidate) { return candidate.name == experiment_name; });
  if (info == config.experiments.end()) {
    throw MiluvError(Under(root, kExperimentsFile), 0, "experiment",
                     "no experiment \"" + experiment_name + "\"");
  }
  experiment.info = *info;
  experiment.anchors =
      EntryOf(config.anchors, experiment.info.anchor_constellation, Under(root, kAnchorsFile));
  for (int k = 1; k <= experiment.info.num_robots; ++k) {
    experiment.robots.push_back(ConfiguredRobot(config, root, k));
  }
  RequireDistinctIds(experiment, Under(root, kTagsFile));
  std::map<RangeKey, size_t> range_index;
  for (MiluvRobot& robot : experiment.robots) {
    ReadRobotFiles(root, &robot, &experiment, &range_index);
  }
  std::sort(experiment.ranges.begin(), experiment.ranges.end(), RangeBefore);
  return experiment;
}

void WriteMiluv(const MiluvExperiment& experiment, const std::string& root) {
  RequireWritable(experiment);
  WriteConfig(experiment, root);
  for (const MiluvRobot& robot : experiment.robots) WriteRobotFiles(experiment, robot, root);
}

MiluvExperiment FromSimulation(const Sim3dTrial& trial, const std::string& name) {
  const Sim3dConfig& config = trial.config;
  MiluvExperiment experiment;
  experiment.info = {name,  config.num_robots, 2, static_cast<int>(config.anchors.size()),
                     "sim", "simulated"};
  for (size_t m = 0; m < config.anchors.size(); ++m) {
    experiment.anchors[static_cast<int>(m)] = config.anchors[m];
  }
  for (int k = 1; k <= config.num_robots; ++k) {
    experiment.robots.push_back(SimulatedRobot(trial, k));
  }
  for (const Sim3dEvent& event : trial.events) AddSimulatedEvent(trial, event, &experiment);
  std::sort(experiment.ranges.begin(), experiment.ranges.end(), RangeBefore);
  return experiment;
}

std::vector<MiluvSampleRow> ReadMiluvSample(const std::string& path) {
  CsvReader csv(path);
  const RangeColumns range_columns(csv);
  const std::vector<PoseColumns> pose_columns = SamplePoseColumns(csv);
  std::vector<MiluvSampleRow> rows;
  while (csv.ReadRow()) {
    MiluvSampleRow row;
    row.range = range_columns.Parse(csv);
    for (const PoseColumns& robot : pose_columns) {
      const std::vector<double> r = csv.Numbers(robot.position, 3);
      const std::vector<double> q = csv.Numbers(robot.orientation, 4);  // x y z w
      row.poses[robot.robot] = {row.range.time, Eigen::Vector3d(r[0], r[1], r[2]),
                                Quaternion(csv, robot.orientation, q[3], q[0], q[1], q[2])};
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace dclipse::datasets
