#include "experiments/robot_stream.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

#include "consensus/comm_graph.h"
#include "consensus/robot_protocol.h"
#include "datasets/csv.h"
#include "experiments/text_records.h"
#include "factors/altitude.h"
#include "factors/global_position.h"
#include "factors/inter_robot_range.h"
#include "factors/pose.h"
#include "factors/range_to_anchor.h"
#include "lie/matrix_checks.h"
#include "lie/same_state.h"

namespace dclipse::experiments {
namespace {

constexpr char kMagic[] = "dclipse.robot_stream.v1";

// ---------------------------------------------------------------- writing

// One record's text: its tag, then each field after a blank.
class Fields {
 public:
  explicit Fields(std::string_view tag) : text_(tag) {}

  Fields& Text(std::string_view text) {
    text_ += ' ';
    text_ += text;
    return *this;
  }
  Fields& Int(long long value) { return Text(std::to_string(value)); }
  Fields& Unsigned(unsigned long long value) { return Text(std::to_string(value)); }
  Fields& Double(double value) { return Text(datasets::FormatDouble(value)); }
  // The entries in Eigen's storage order (a vector's in order).
  template <class Derived>
  Fields& Doubles(const Eigen::DenseBase<Derived>& values) {
    for (Eigen::Index i = 0; i < values.size(); ++i) Double(values.derived().data()[i]);
    return *this;
  }
  Fields& Key(const lie::BlockKey& key) { return Int(key.robot).Int(key.part).Int(key.step); }

  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// ---------------------------------------------------------------- reading

// ---------------------------------------------------------------- factors

double Variance(const factors::Factor& factor) { return factor.noise().covariance()(0, 0); }

template <class G>
using SpaceVector = typename factors::PoseTraits<G>::Vector;
template <class G>
constexpr int kSpaceDim = factors::PoseTraits<G>::kSpaceDim;

// One factor class's fields: Write appends them, Read rebuilds the factor.
template <class G>
struct RangeToAnchorCodec {
  using Factor = factors::RangeToAnchor<G>;
  static constexpr char kType[] = "range_to_anchor";
  static void Write(const Factor& f, Fields& out) {
    out.Key(f.blocks()[0].key).Double(f.measurement()(0)).Double(Variance(f));
    out.Doubles(f.anchor()).Doubles(f.lever_arm());
  }
  static Factor Read(TextRecord& in) {
    const lie::BlockKey key = in.Key("key");
    const double range = in.Finite("range");
    const double variance = in.Positive("variance");
    const SpaceVector<G> anchor = in.Vector<kSpaceDim<G>>("anchor");
    const SpaceVector<G> lever_arm = in.Vector<kSpaceDim<G>>("lever_arm");
    return Factor(key, range, anchor, variance, lever_arm);
  }
};

template <class G>
struct InterRobotRangeCodec {
  using Factor = factors::InterRobotRange<G>;
  static constexpr char kType[] = "inter_robot_range";
  static void Write(const Factor& f, Fields& out) {
    out.Key(f.blocks()[0].key).Key(f.blocks()[1].key).Double(f.measurement()(0));
    out.Double(Variance(f)).Doubles(f.lever_arm_a()).Doubles(f.lever_arm_b());
  }
  static Factor Read(TextRecord& in) {
    const lie::BlockKey key_i = in.Key("key_i");
    const lie::BlockKey key_j = in.Key("key_j");
    const double range = in.Finite("range");
    const double variance = in.Positive("variance");
    const SpaceVector<G> lever_arm_a = in.Vector<kSpaceDim<G>>("lever_arm_a");
    const SpaceVector<G> lever_arm_b = in.Vector<kSpaceDim<G>>("lever_arm_b");
    return Factor(key_i, key_j, range, variance, lever_arm_a, lever_arm_b);
  }
};

template <class G>
struct GlobalPositionCodec {
  using Factor = factors::GlobalPosition<G>;
  static constexpr char kType[] = "global_position";
  static constexpr int kDim = kSpaceDim<G>;
  using Covariance = Eigen::Matrix<double, kDim, kDim, Eigen::RowMajor>;
  static void Write(const Factor& f, Fields& out) {
    out.Key(f.blocks()[0].key).Doubles(f.measurement());
    out.Doubles(Covariance(f.noise().covariance())).Doubles(f.lever_arm());
  }
  static Factor Read(TextRecord& in) {
    const lie::BlockKey key = in.Key("key");
    const SpaceVector<G> measurement = in.Vector<kDim>("measurement");
    const Eigen::Matrix<double, kDim * kDim, 1> entries = in.Vector<kDim * kDim>("covariance");
    const SpaceVector<G> lever_arm = in.Vector<kSpaceDim<G>>("lever_arm");
    const Covariance covariance = Eigen::Map<const Covariance>(entries.data());
    return Factor(key, measurement, covariance, lever_arm);
  }
};

template <class G>
struct AltitudeCodec {
  using Factor = factors::Altitude<G>;
  static constexpr char kType[] = "altitude";
  static void Write(const Factor& f, Fields& out) {
    out.Key(f.blocks()[0].key).Double(f.measurement()(0)).Double(Variance(f)).Double(f.bias());
  }
  static Factor Read(TextRecord& in) {
    const lie::BlockKey key = in.Key("key");
    const double measurement = in.Finite("measurement");
    const double variance = in.Positive("variance");
    const double bias = in.Finite("bias");
    return Factor(key, measurement, variance, bias);
  }
};

template <class G>
struct AltitudeWithBiasCodec {
  using Factor = factors::AltitudeWithBias<G>;
  static constexpr char kType[] = "altitude_with_bias";
  static void Write(const Factor& f, Fields& out) {
    out.Key(f.blocks()[0].key).Key(f.blocks()[1].key).Double(f.measurement()(0));
    out.Double(Variance(f));
  }
  static Factor Read(TextRecord& in) {
    const lie::BlockKey pose_key = in.Key("pose_key");
    const lie::BlockKey bias_key = in.Key("bias_key");
    const double measurement = in.Finite("measurement");
    const double variance = in.Positive("variance");
    return Factor(pose_key, bias_key, measurement, variance);
  }
};

// A factor class of one group: its type and group fields, and its codec.
struct FactorCodec {
  const char* type;
  lie::GroupKind group;
  // Appends the type, the group and the fields; false (nothing appended) if
  // the factor is not of this class.
  bool (*write)(const factors::Factor& factor, Fields& out);
  std::shared_ptr<const factors::Factor> (*read)(TextRecord& in);
};

template <template <class> class Codec, class G>
FactorCodec CodecOf() {
  return {Codec<G>::kType, lie::KindOf<G>(),
          [](const factors::Factor& factor, Fields& out) {
            const auto* typed = dynamic_cast<const typename Codec<G>::Factor*>(&factor);
            if (typed == nullptr) return false;
            out.Text(Codec<G>::kType).Text(lie::GroupName(lie::KindOf<G>()));
            Codec<G>::Write(*typed, out);
            return true;
          },
          [](TextRecord& in) -> std::shared_ptr<const factors::Factor> {
            return std::make_shared<typename Codec<G>::Factor>(Codec<G>::Read(in));
          }};
}

const std::vector<FactorCodec>& FactorCodecs() {
  using lie::SE2;
  using lie::SE23;
  using lie::SE3;
  static const std::vector<FactorCodec> codecs = {
      CodecOf<RangeToAnchorCodec, SE2>(),     CodecOf<RangeToAnchorCodec, SE3>(),
      CodecOf<RangeToAnchorCodec, SE23>(),    CodecOf<InterRobotRangeCodec, SE2>(),
      CodecOf<InterRobotRangeCodec, SE3>(),   CodecOf<InterRobotRangeCodec, SE23>(),
      CodecOf<GlobalPositionCodec, SE2>(),    CodecOf<GlobalPositionCodec, SE3>(),
      CodecOf<GlobalPositionCodec, SE23>(),   CodecOf<AltitudeCodec, SE3>(),
      CodecOf<AltitudeCodec, SE23>(),         CodecOf<AltitudeWithBiasCodec, SE3>(),
      CodecOf<AltitudeWithBiasCodec, SE23>(),
  };
  return codecs;
}

void AppendFactor(const factors::Factor& factor, Fields& out) {
  for (const FactorCodec& codec : FactorCodecs()) {
    if (codec.write(factor, out)) return;
  }
  throw std::invalid_argument("robot stream: a factor of type \"" + factor.type() + "\" (group " +
                              lie::GroupName(factor.blocks().at(0).kind) +
                              ") has no record in the format");
}

std::shared_ptr<const factors::Factor> ReadFactor(TextRecord& in) {
  const std::string type(in.Next("type"));
  const FactorCodec* of_type = nullptr;
  std::string known;
  for (const FactorCodec& codec : FactorCodecs()) {
    if (type == codec.type) of_type = &codec;
    if (known.find(codec.type) == std::string::npos) {
      known += std::string(known.empty() ? "" : ", ") + codec.type;
    }
  }
  if (of_type == nullptr) {
    in.Fail("type", "unknown factor type \"" + type + "\" (known: " + known + ")");
  }
  const lie::GroupKind group = ReadGroup(in, "group");
  for (const FactorCodec& codec : FactorCodecs()) {
    if (type != codec.type || group != codec.group) continue;
    try {
      return codec.read(in);
    } catch (const std::invalid_argument& e) {
      in.Fail(type, e.what());
    }
  }
  in.Fail("group", "factor type \"" + type + "\" has no group " + lie::GroupName(group));
}

// ---------------------------------------------------------------- models

Fields ModelRecord(int robot, const consensus::RobotModel& model) {
  Fields out("model");
  out.Int(robot);
  if (const auto* planar = dynamic_cast<const consensus::PlanarUnicycleRobot*>(&model)) {
    const filters::UnicycleNoise& noise = planar->model().noise();
    out.Text("planar_unicycle").Double(noise.gyro_std).Double(noise.speed_std);
    out.Double(noise.lateral_std).Doubles(planar->zero_rmi_variance_rate());
    return out;
  }
  if (const auto* imu = dynamic_cast<const consensus::ImuRobot*>(&model)) {
    const filters::ImuNoise& noise = imu->model().noise();
    out.Text("imu").Double(noise.gyro_density).Double(noise.accel_density);
    out.Double(noise.gyro_bias_walk).Double(noise.accel_bias_walk);
    out.Doubles(imu->model().gravity()).Doubles(imu->zero_rmi_variance_rate());
    return out;
  }
  throw std::invalid_argument("robot stream: robot " + std::to_string(robot) +
                              "'s model is of a kind the format does not have");
}

std::shared_ptr<const consensus::RobotModel> ReadModel(TextRecord& in, int robot) {
  if (in.Integer("robot") != robot) {
    in.Fail("robot", "expected robot " + std::to_string(robot) +
                         "'s model (one per robot, in the order 1..N)");
  }
  const std::string kind(in.Next("kind"));
  if (kind == "planar_unicycle") {
    filters::UnicycleNoise noise;
    noise.gyro_std = in.NonNegative("gyro_std");
    noise.speed_std = in.NonNegative("speed_std");
    noise.lateral_std = in.NonNegative("lateral_std");
    const Eigen::Vector3d rate = in.Vector<3>("zero_rmi_rate");
    in.Done();
    return std::make_shared<consensus::PlanarUnicycleRobot>(filters::UnicycleModel(noise), rate);
  }
  if (kind == "imu") {
    filters::ImuNoise noise;
    noise.gyro_density = in.NonNegative("gyro_density");
    noise.accel_density = in.NonNegative("accel_density");
    noise.gyro_bias_walk = in.NonNegative("gyro_bias_walk");
    noise.accel_bias_walk = in.NonNegative("accel_bias_walk");
    const Eigen::Vector3d gravity = in.Vector<3>("gravity");
    const filters::ImuPreintegrator::VarianceRate rate = in.Vector<15>("zero_rmi_rate");
    in.Done();
    return std::make_shared<consensus::ImuRobot>(filters::ImuModel(noise, gravity), rate);
  }
  in.Fail("kind", "unknown robot model \"" + kind + "\" (known: planar_unicycle, imu)");
}

// ---------------------------------------------------------------- belief

// A block of the group with `size` ambient entries (a Euclidean block's
// size; a group's own is fixed).
void WriteBelief(const filters::Belief& belief, std::ostream& out) {
  out << Fields("belief").Int(belief.mean.NumBlocks()).Int(belief.mean.Dim()).text() << '\n';
  for (const lie::CompositeState::Block& block : belief.mean.blocks()) {
    Fields record("block");
    record.Key(block.key).Text(lie::GroupName(block.value)).Int(lie::AmbientSize(block.value));
    const double* data = lie::AmbientData(block.value);
    for (int i = 0; i < lie::AmbientSize(block.value); ++i) record.Double(data[i]);
    out << record.text() << '\n';
  }
  for (Eigen::Index i = 0; i < belief.covariance.rows(); ++i) {
    out << Fields("covariance").Int(i).Doubles(belief.covariance.row(i).eval()).text() << '\n';
  }
}

void ReadBlock(TextRecord& in, lie::CompositeState& mean) {
  const lie::BlockKey key = in.Key("key");
  const lie::GroupKind kind = ReadGroup(in, "group");
  const bool euclidean = kind == lie::GroupKind::kEuclidean;
  const long fixed = euclidean ? 0 : lie::AmbientSize(lie::BlankValue(kind, 0));
  const long size =
      euclidean ? in.Integer("ambient_size", 1, 1 << 20) : in.Integer("ambient_size", fixed, fixed);
  lie::BlockValue value = lie::BlankValue(kind, size);
  const Eigen::VectorXd values = in.Vector("value", size);
  std::copy(values.data(), values.data() + size, lie::MutableAmbientData(value));
  in.Done();
  if (mean.Contains(key)) in.Fail("key", "block " + lie::ToString(key) + " appears twice");
  mean.AddValue(key, std::move(value));
}

// The initial belief, which must be of robot `robot`'s full state.
filters::Belief ReadBelief(TextRecordSource& source, const RobotStart& start) {
  TextRecord head = source.Expect("belief");
  const long num_blocks = head.Integer("num_blocks", 1);
  const long dim = head.Integer("dim", 1);
  head.Done();
  filters::Belief belief;
  for (long b = 0; b < num_blocks; ++b) {
    TextRecord block = source.Expect("block");
    ReadBlock(block, belief.mean);
  }
  if (belief.mean.Dim() != dim) {
    head.Fail("dim", std::to_string(dim) + ", but the blocks' tangent dimensions add up to " +
                         std::to_string(belief.mean.Dim()));
  }
  belief.covariance.resize(dim, dim);
  for (long i = 0; i < dim; ++i) {
    TextRecord row = source.Expect("covariance");
    row.Integer("row", i, i);
    belief.covariance.row(i) = row.Vector("value", dim).transpose();
    row.Done();
  }
  const consensus::CommGraph graph(start.num_robots, start.edges);
  std::vector<lie::BlockKey> expected;
  for (int r : graph.FullState(start.robot)) {
    const std::vector<lie::BlockKey> keys = start.models[r - 1]->Keys(r);
    expected.insert(expected.end(), keys.begin(), keys.end());
  }
  if (belief.mean.Keys() != expected) {
    head.Fail("block", "the blocks are not robot " + std::to_string(start.robot) +
                           "'s full state (its own and its neighbours' blocks, ascending)");
  }
  try {
    lie::RequireCovariance(belief.covariance, dim, "belief", "covariance");
  } catch (const std::invalid_argument& e) {
    head.Fail("covariance", e.what());
  }
  return belief;
}

// ---------------------------------------------------------------- head

void WriteStart(const RobotStart& start, std::ostream& out) {
  out << kMagic << '\n';
  out << Fields("robot").Int(start.robot).text() << '\n';
  out << Fields("team").Int(start.num_robots).text() << '\n';
  out << Fields("trial").Unsigned(start.key.seed).Int(start.key.index).text() << '\n';
  for (int r = 1; r <= start.num_robots; ++r) {
    out << ModelRecord(r, *start.models.at(r - 1)).text() << '\n';
  }
  for (const auto& [i, j] : start.edges) out << Fields("edge").Int(i).Int(j).text() << '\n';
  WriteBelief(start.initial, out);
}

RobotStart ReadStart(TextRecordSource& source) {
  constexpr long kMaxTeam = 1 << 16;
  RobotStart start;
  source.ExpectMagic(kMagic, "a robot stream");
  TextRecord robot = source.Expect("robot");
  const long id = robot.Integer("robot", 1, kMaxTeam);
  robot.Done();
  TextRecord team = source.Expect("team");
  start.num_robots = static_cast<int>(team.Integer("num_robots", 1, kMaxTeam));
  team.Done();
  if (id > start.num_robots) {
    robot.Fail("robot", "unknown robot id " + std::to_string(id) + " (the team is robots 1.." +
                            std::to_string(start.num_robots) + ")");
  }
  start.robot = static_cast<int>(id);
  source.set_num_robots(start.num_robots);
  TextRecord trial = source.Expect("trial");
  start.key.seed = trial.Unsigned("seed");
  start.key.index = static_cast<int>(trial.Integer("index", 0, std::numeric_limits<int>::max()));
  trial.Done();
  for (int r = 1; r <= start.num_robots; ++r) {
    TextRecord model = source.Expect("model");
    start.models.push_back(ReadModel(model, r));
  }
  while (std::optional<TextRecord> edge = source.NextIf("edge")) {
    const int i = edge->Robot("i");
    const int j = edge->Robot("j");
    edge->Done();
    try {
      std::vector<std::pair<int, int>> edges = start.edges;
      edges.emplace_back(i, j);
      const consensus::CommGraph check(start.num_robots, edges);
      start.edges = std::move(edges);
    } catch (const std::invalid_argument& e) {
      edge->Fail("", e.what());
    }
  }
  start.initial = ReadBelief(source, start);
  return start;
}

// ---------------------------------------------------------------- events

std::string EventRecord(long sequence, const TeamEvent& event) {
  return std::visit(Overloaded{
                        [&](const RobotInput& input) {
                          Fields out("input");
                          out.Int(sequence).Double(event.time).Double(input.dt);
                          return out.Int(input.u.size()).Doubles(input.u).text();
                        },
                        [&](const RobotMeasurement& measurement) {
                          Fields out("measurement");
                          out.Int(sequence).Double(event.time).Int(measurement.observers.size());
                          for (int observer : measurement.observers) out.Int(observer);
                          AppendFactor(*measurement.factor, out);
                          return out.text();
                        },
                        [&](const ExchangeSlot& slot) {
                          Fields out("slot");
                          return out.Int(sequence).Double(event.time).Int(slot.index).text();
                        },
                    },
                    event.data);
}

RobotMeasurement ReadMeasurement(TextRecord& in, int robot) {
  RobotMeasurement measurement;
  const long count = in.Integer("num_observers", 1, std::numeric_limits<int>::max());
  for (long k = 0; k < count; ++k) {
    const std::string field = "observers[" + std::to_string(k) + "]";
    const int observer = in.Robot(field);
    if (std::count(measurement.observers.begin(), measurement.observers.end(), observer) > 0) {
      in.Fail(field, "robot " + std::to_string(observer) + " is listed twice");
    }
    measurement.observers.push_back(observer);
  }
  if (std::count(measurement.observers.begin(), measurement.observers.end(), robot) == 0) {
    in.Fail("observers",
            "robot " + std::to_string(robot) + "'s stream holds a measurement it does not observe");
  }
  measurement.factor = ReadFactor(in);
  return measurement;
}

// The size of a robot's input sample: [omega, v] or [gyro; accel].
long InputSize(const consensus::RobotModel& model) {
  return dynamic_cast<const consensus::ImuRobot*>(&model) != nullptr ? 6 : 2;
}

// Where the previous record (an event or a round) left the stream: its
// sequence number and time, and whether it was a round, which the event
// with its sequence number may follow.
struct StreamPosition {
  long sequence = -1;
  double time = -std::numeric_limits<double>::infinity();
  bool after_round = false;
};

void CheckOrder(TextRecord& in, const StreamPosition& previous, long sequence, double time,
                bool is_round) {
  const bool follows = sequence > previous.sequence ||
                       (sequence == previous.sequence && previous.after_round && !is_round);
  if (previous.sequence >= 0 && !follows) {
    in.Fail("sequence", std::to_string(sequence) + " does not follow the previous record's " +
                            std::to_string(previous.sequence));
  }
  if (time < previous.time) {
    in.Fail("time", "out-of-order timestamp " + datasets::FormatDouble(time) +
                        " s, before the previous record's " +
                        datasets::FormatDouble(previous.time) + " s");
  }
}

RmiRound ReadRound(TextRecord& in, StreamPosition& position) {
  RmiRound round;
  round.sequence = in.Integer("sequence", 0);
  round.time = in.Finite("time");
  CheckOrder(in, position, round.sequence, round.time, true);
  in.Done();
  position = {round.sequence, round.time, true};
  return round;
}

// The event of an input, measurement or slot record (sequence and time
// checked against the previous record's).
StreamEvent ReadEvent(TextRecord& in, const RobotStart& start, StreamPosition& position) {
  const int robot = start.robot;
  const std::string& tag = in.tag();
  if (tag != "input" && tag != "measurement" && tag != "slot") {
    in.Fail("", "unknown record \"" + tag + "\" (expected input, measurement, slot, round or end)");
  }
  StreamEvent out;
  out.sequence = in.Integer("sequence", 0);
  out.event.time = in.Finite("time");
  CheckOrder(in, position, out.sequence, out.event.time, false);
  position = {out.sequence, out.event.time, false};
  if (tag == "input") {
    RobotInput input;
    input.robot = robot;
    input.dt = in.Positive("dt");
    const long size = InputSize(*start.models[robot - 1]);
    in.Integer("size", size, size);
    input.u = in.Vector("u", size);
    out.event.data = std::move(input);
  } else if (tag == "measurement") {
    out.event.data = ReadMeasurement(in, robot);
  } else {
    out.event.data = ExchangeSlot{in.Integer("index", 0)};
  }
  in.Done();
  return out;
}

void ReadEvents(TextRecordSource& source, RobotStream& stream) {
  std::vector<StreamEvent>& events = stream.events;
  StreamPosition position;
  while (true) {
    std::optional<TextRecord> record = source.Next();
    if (!record) {
      throw datasets::DataFileError(source.path(), source.line(), "",
                                    "truncated: the file ends before its \"end\" record");
    }
    if (record->tag() == "end") {
      record->Integer("num_events", static_cast<long>(events.size()),
                      static_cast<long>(events.size()));
      record->Done();
      if (std::optional<TextRecord> after = source.Next()) {
        after->Fail("", "a \"" + after->tag() + "\" record after the \"end\" record");
      }
      return;
    }
    if (record->tag() == "round") {
      stream.rounds.push_back(ReadRound(*record, position));
    } else {
      events.push_back(ReadEvent(*record, stream.start, position));
    }
  }
}

// ---------------------------------------------------------------- the team

[[noreturn]] void Disagree(const std::string& what) {
  throw std::invalid_argument("robot streams: " + what);
}

// Robot r's blocks of a belief that holds them, with their marginal.
filters::Belief OwnBlocks(const filters::Belief& belief, int robot) {
  filters::Belief own;
  own.mean = belief.mean.SubsetByRobots({robot});
  const std::vector<int> indices = belief.mean.TangentIndices(own.mean.Keys());
  own.covariance = belief.covariance(indices, indices);
  return own;
}

// The robots that must hold an event: an input its robot, a measurement its
// observers, a slot everyone.
std::vector<int> Holders(const TeamEvent& event, int num_robots) {
  return std::visit(Overloaded{
                        [](const RobotInput& input) { return std::vector<int>{input.robot}; },
                        [](const RobotMeasurement& m) {
                          std::vector<int> robots = m.observers;
                          std::sort(robots.begin(), robots.end());
                          return robots;
                        },
                        [&](const ExchangeSlot&) {
                          std::vector<int> robots(num_robots);
                          for (int r = 1; r <= num_robots; ++r) robots[r - 1] = r;
                          return robots;
                        },
                    },
                    event.data);
}

// The event's record without its sequence number: two streams' copies of
// one event are the same event if these agree.
std::string EventText(const TeamEvent& event) { return EventRecord(0, event); }

// The streams' events in sequence order, once each.
std::vector<TeamEvent> MergeEvents(const std::vector<RobotStream>& streams) {
  struct Held {
    long sequence;
    int robot;
    const TeamEvent* event;
  };
  std::vector<Held> held;
  for (const RobotStream& stream : streams) {
    for (const StreamEvent& e : stream.events) {
      held.push_back({e.sequence, stream.start.robot, &e.event});
    }
  }
  std::stable_sort(held.begin(), held.end(),
                   [](const Held& a, const Held& b) { return a.sequence < b.sequence; });
  std::vector<TeamEvent> events;
  for (size_t begin = 0; begin < held.size();) {
    size_t end = begin;
    std::vector<int> robots;
    const std::string text = EventText(*held[begin].event);
    for (; end < held.size() && held[end].sequence == held[begin].sequence; ++end) {
      robots.push_back(held[end].robot);
      if (end > begin && EventText(*held[end].event) != text) {
        Disagree("event " + std::to_string(held[begin].sequence) + ": robot " +
                 std::to_string(held[end].robot) + "'s differs from robot " +
                 std::to_string(held[begin].robot) + "'s");
      }
    }
    if (robots != Holders(*held[begin].event, static_cast<int>(streams.size()))) {
      Disagree("event " + std::to_string(held[begin].sequence) + " (" + text +
               ") is not in the stream of every robot that sees it, or in another's");
    }
    events.push_back(*held[begin].event);
    begin = end;
  }
  return events;
}

// Every robot's start of the trial, robot r's at r - 1.
std::vector<RobotStart> StartsOf(const Trial& trial) {
  const int n = trial.num_robots();
  const consensus::CommGraph graph(n, trial.edges());
  std::vector<RobotStart> starts;
  for (int r = 1; r <= n; ++r) {
    starts.push_back({r, n, trial.key(), trial.robot_models(), trial.edges(), {}});
    starts.back().initial = trial.InitialBelief(graph.FullState(r));
  }
  return starts;
}

// The team's RMI rounds (RmiRound), event by event in the trial's order:
// the rule of consensus::Protocol, which holds a round at every slot and
// before an inter-robot measurement of any of its observers, unless one was
// held at that instant.
class RoundSchedule {
 public:
  explicit RoundSchedule(bool has_edges) : has_edges_(has_edges) {}

  // The round that event `sequence` opens, if it needs a record.
  std::optional<RmiRound> Before(long sequence, const TeamEvent& event) {
    if (std::abs(event.time - last_round_) < consensus::kSameInstant) return std::nullopt;
    if (std::holds_alternative<ExchangeSlot>(event.data) && has_edges_) {
      last_round_ = event.time;  // the slot's own round, no record
      return std::nullopt;
    }
    const auto* measurement = std::get_if<RobotMeasurement>(&event.data);
    if (measurement == nullptr) return std::nullopt;
    for (int observer : measurement->observers) {
      if (consensus::RobotProtocol::IsInterRobot(observer, *measurement->factor)) {
        last_round_ = event.time;
        return RmiRound{sequence, event.time};
      }
    }
    return std::nullopt;
  }

 private:
  bool has_edges_;
  double last_round_ = -1.0;  // consensus::RobotProtocol's start
};

// For every event in the trial's order: on_round(round) if it opens a
// round, then on_event(r, sequence, event) for every robot r that holds it;
// throws std::invalid_argument for an event that names a robot outside the
// team.
void ForEachHeldEvent(const Trial& trial, const std::function<void(const RmiRound&)>& on_round,
                      const std::function<void(int, long, const TeamEvent&)>& on_event) {
  const int n = trial.num_robots();
  RoundSchedule schedule(!trial.edges().empty());
  long sequence = 0;
  trial.ForEachEvent([&](const TeamEvent& event) {
    const std::vector<int> holders = Holders(event, n);
    for (int r : holders) {
      if (r < 1 || r > n) {
        throw std::invalid_argument("robot streams: event " + std::to_string(sequence) +
                                    " names robot " + std::to_string(r) + " of a team of " +
                                    std::to_string(n));
      }
    }
    if (const std::optional<RmiRound> round = schedule.Before(sequence, event)) on_round(*round);
    for (int r : holders) on_event(r, sequence, event);
    ++sequence;
  });
}

std::string RoundRecord(const RmiRound& round) {
  return Fields("round").Int(round.sequence).Double(round.time).text();
}

// One robot's stream file being written: its start, then its events'
// records, then the end record.
class StreamFile {
 public:
  StreamFile(std::string path, const RobotStart& start) : path_(std::move(path)), out_(path_) {
    if (!out_) throw datasets::DataFileError(path_, 0, "", "cannot create the file");
    WriteStart(start, out_);
  }
  void Add(const std::string& record) {
    out_ << record << '\n';
    ++count_;
  }
  void AddRound(const std::string& record) { out_ << record << '\n'; }
  // Writes the end record and closes the file; throws if a write failed.
  void Finish() {
    out_ << Fields("end").Int(count_).text() << '\n';
    out_.close();
    if (!out_) throw datasets::DataFileError(path_, 0, "", "writing the file failed");
  }

 private:
  std::string path_;
  std::ofstream out_;
  long count_ = 0;
};

}  // namespace

std::vector<RobotStream> SplitIntoRobotStreams(const Trial& trial) {
  std::vector<RobotStream> streams;
  for (RobotStart& start : StartsOf(trial)) streams.push_back({std::move(start), {}, {}});
  ForEachHeldEvent(
      trial,
      [&](const RmiRound& round) {
        for (RobotStream& stream : streams) stream.rounds.push_back(round);
      },
      [&](int robot, long sequence, const TeamEvent& event) {
        streams[robot - 1].events.push_back({sequence, event});
      });
  return streams;
}

void WriteRobotStream(const RobotStream& stream, const std::string& path) {
  StreamFile file(path, stream.start);
  size_t next_round = 0;
  for (const StreamEvent& event : stream.events) {
    for (;
         next_round < stream.rounds.size() && stream.rounds[next_round].sequence <= event.sequence;
         ++next_round) {
      file.AddRound(RoundRecord(stream.rounds[next_round]));
    }
    file.Add(EventRecord(event.sequence, event.event));
  }
  for (; next_round < stream.rounds.size(); ++next_round) {
    file.AddRound(RoundRecord(stream.rounds[next_round]));
  }
  file.Finish();
}

RobotStream ReadRobotStream(const std::string& path) {
  TextRecordSource source(path);
  RobotStream stream;
  stream.start = ReadStart(source);
  ReadEvents(source, stream);
  return stream;
}

std::string RobotStreamPath(const std::string& dir, int robot) {
  return (std::filesystem::path(dir) / ("robot_" + std::to_string(robot) + ".stream")).string();
}

std::string EvaluationTimesPath(const std::string& dir) {
  return (std::filesystem::path(dir) / "evaluation_times").string();
}

constexpr const char* kTimesMagic = "dclipse.evaluation_times.v1";

void WriteEvaluationTimes(const std::vector<double>& times, const std::string& path) {
  std::ofstream out(path);
  Fields record("times");
  record.Int(static_cast<long>(times.size()));
  for (double t : times) record.Double(t);
  out << kTimesMagic << '\n' << record.text() << '\n';
  out.close();
  if (!out) throw datasets::DataFileError(path, 0, "", "cannot be written");
}

std::vector<double> ReadEvaluationTimes(const std::string& path) {
  TextRecordSource source(path);
  source.ExpectMagic(kTimesMagic, "evaluation times");
  TextRecord record = source.Expect("times");
  const long count = record.Integer("count", 1, std::numeric_limits<int>::max());
  std::vector<double> times;
  for (long k = 0; k < count; ++k) {
    times.push_back(record.Entry("times", k));
    if (k > 0 && !(times[k] > times[k - 1])) {
      record.Fail("times[" + std::to_string(k) + "]", "the times must ascend");
    }
  }
  record.Done();
  if (std::optional<TextRecord> after = source.Next()) after->Fail("", "a line after the times");
  return times;
}

std::vector<std::string> WriteRobotStreams(const Trial& trial, const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw datasets::DataFileError(dir, 0, "", "cannot create the directory");
  std::vector<std::string> paths;
  std::vector<std::unique_ptr<StreamFile>> files;
  for (const RobotStart& start : StartsOf(trial)) {
    paths.push_back(RobotStreamPath(dir, start.robot));
    files.push_back(std::make_unique<StreamFile>(paths.back(), start));
  }
  // One pass over the trial, each record formatted once for all its robots.
  long formatted = -1;
  std::string record;
  ForEachHeldEvent(
      trial,
      [&](const RmiRound& round) {
        const std::string text = RoundRecord(round);
        for (const std::unique_ptr<StreamFile>& file : files) file->AddRound(text);
      },
      [&](int robot, long sequence, const TeamEvent& event) {
        if (sequence != formatted) {
          record = EventRecord(sequence, event);
          formatted = sequence;
        }
        files[robot - 1]->Add(record);
      });
  for (const std::unique_ptr<StreamFile>& file : files) file->Finish();
  return paths;
}

StreamedTrial::StreamedTrial(std::vector<RobotStream> streams) {
  const int n = static_cast<int>(streams.size());
  if (n == 0) Disagree("no stream");
  std::sort(streams.begin(), streams.end(), [](const RobotStream& a, const RobotStream& b) {
    return a.start.robot < b.start.robot;
  });
  const RobotStart& first = streams[0].start;
  for (int r = 1; r <= n; ++r) {
    const RobotStart& start = streams[r - 1].start;
    if (start.robot != r || start.num_robots != n) {
      Disagree("expected one stream per robot 1.." + std::to_string(n) + ", found robot " +
               std::to_string(start.robot) + " of a team of " + std::to_string(start.num_robots));
    }
    if (start.key.seed != first.key.seed || start.key.index != first.key.index ||
        start.edges != first.edges) {
      Disagree("robot " + std::to_string(r) + "'s trial key or edges differ from robot 1's");
    }
    for (int m = 1; m <= n; ++m) {
      if (ModelRecord(m, *start.models.at(m - 1)).text() !=
          ModelRecord(m, *streams[m - 1].start.models.at(m - 1)).text()) {
        Disagree("robot " + std::to_string(r) + "'s model of robot " + std::to_string(m) +
                 " differs from robot " + std::to_string(m) + "'s own");
      }
    }
    models_.push_back(start.models[r - 1]);
    own_blocks_.push_back(OwnBlocks(start.initial, r));
  }
  set_key(first.key);
  edges_ = first.edges;
  for (const RobotStream& stream : streams) {
    const filters::Belief& initial = stream.start.initial;
    const filters::Belief assembled = InitialBelief(initial.mean.Robots());
    if (!lie::SameState(initial.mean, assembled.mean) ||
        initial.covariance != assembled.covariance) {
      Disagree("robot " + std::to_string(stream.start.robot) +
               "'s initial belief is not the robots' own blocks, block-diagonal");
    }
  }
  events_ = MergeEvents(streams);
  CheckRounds(streams);
}

void StreamedTrial::CheckRounds(const std::vector<RobotStream>& streams) const {
  std::vector<RmiRound> schedule;
  ForEachHeldEvent(
      *this, [&](const RmiRound& round) { schedule.push_back(round); },
      [](int, long, const TeamEvent&) {});
  for (const RobotStream& stream : streams) {
    const bool same = std::equal(schedule.begin(), schedule.end(), stream.rounds.begin(),
                                 stream.rounds.end(), [](const RmiRound& a, const RmiRound& b) {
                                   return a.sequence == b.sequence && a.time == b.time;
                                 });
    if (!same) {
      Disagree("robot " + std::to_string(stream.start.robot) +
               "'s rounds are not the team's RMI round schedule (" +
               std::to_string(stream.rounds.size()) + " rounds where the events call for " +
               std::to_string(schedule.size()) + ")");
    }
  }
}

filters::Belief StreamedTrial::InitialBelief(const std::vector<int>& robots) const {
  filters::Belief belief;
  int dim = 0;
  for (int r : robots) {
    if (r < 1 || r > num_robots()) Disagree("no stream of robot " + std::to_string(r));
    dim += own_blocks_[r - 1].mean.Dim();
  }
  belief.covariance = Eigen::MatrixXd::Zero(dim, dim);
  for (int r : robots) {
    const filters::Belief& own = own_blocks_[r - 1];
    const int offset = belief.mean.Dim();
    for (const lie::CompositeState::Block& block : own.mean.blocks()) {
      belief.mean.AddValue(block.key, block.value);
    }
    belief.covariance.block(offset, offset, own.mean.Dim(), own.mean.Dim()) = own.covariance;
  }
  return belief;
}

lie::BlockValue StreamedTrial::TruePose(int robot, double t) const {
  throw std::out_of_range("StreamedTrial: robot streams hold no truth (robot " +
                          std::to_string(robot) + " at " + std::to_string(t) + " s)");
}

void StreamedTrial::ForEachEvent(const std::function<void(const TeamEvent&)>& visit) const {
  for (const TeamEvent& event : events_) visit(event);
}

}  // namespace dclipse::experiments
