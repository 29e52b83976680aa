// Per-robot event streams (experiments/robot_stream.h): every factor type
// written and read back to the bit; the union of a trial's robot streams is
// the trial's events; the distributed estimators on the streams give the
// trial's beliefs bit for bit; every kind of bad input is the documented
// error, naming the file, the line and the field.
#include "experiments/robot_stream.h"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "datasets/csv.h"
#include "datasets/sim2d.h"
#include "datasets/sim3d.h"
#include "experiments/distributed.h"
#include "experiments/simulated_trial.h"
#include "factors/altitude.h"
#include "factors/global_position.h"
#include "factors/inter_robot_range.h"
#include "factors/prior.h"
#include "factors/range_to_anchor.h"
#include "lie/same_state.h"

namespace dclipse::experiments {
namespace {

namespace fs = std::filesystem;

std::uint64_t Bits(double value) {
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits;
}

bool SameBits(const double* a, const double* b, Eigen::Index n) {
  for (Eigen::Index i = 0; i < n; ++i) {
    if (Bits(a[i]) != Bits(b[i])) return false;
  }
  return true;
}

bool SameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && SameBits(a.data(), b.data(), a.size());
}

bool SameBits(const lie::BlockValue& a, const lie::BlockValue& b) {
  return a.index() == b.index() && lie::AmbientSize(a) == lie::AmbientSize(b) &&
         SameBits(lie::AmbientData(a), lie::AmbientData(b), lie::AmbientSize(a));
}

// A random element of a block's group, in ambient storage.
template <class G>
std::vector<double> Ambient(const typename G::Element& element) {
  return std::vector<double>(element.data(), element.data() + element.size());
}

std::vector<double> RandomAmbient(const factors::BlockSpec& spec, std::mt19937& rng) {
  switch (spec.kind) {
    case lie::GroupKind::kSE2:
      return Ambient<lie::SE2>(lie::SE2::Random(rng));
    case lie::GroupKind::kSE3:
      return Ambient<lie::SE3>(lie::SE3::Random(rng));
    case lie::GroupKind::kSE23:
      return Ambient<lie::SE23>(lie::SE23::Random(rng));
    default:
      return Ambient<lie::EuclideanX>(lie::EuclideanX::Random(rng, spec.dof));
  }
}

// The same factor: type, blocks, noise model and measurement to the bit, and
// Evaluate's residual and Jacobians to the bit at three random states.
::testing::AssertionResult SameFactor(const factors::Factor& a, const factors::Factor& b) {
  if (a.type() != b.type()) return ::testing::AssertionFailure() << a.type() << " vs " << b.type();
  if (a.blocks().size() != b.blocks().size()) return ::testing::AssertionFailure() << "blocks";
  for (size_t i = 0; i < a.blocks().size(); ++i) {
    const factors::BlockSpec& x = a.blocks()[i];
    const factors::BlockSpec& y = b.blocks()[i];
    if (x.key != y.key || x.kind != y.kind || x.dof != y.dof) {
      return ::testing::AssertionFailure()
             << "block " << i << ": " << lie::ToString(x.key) << " vs " << lie::ToString(y.key);
    }
  }
  if (!SameBits(a.noise().covariance(), b.noise().covariance()) ||
      !SameBits(a.noise().sqrt_information(), b.noise().sqrt_information())) {
    return ::testing::AssertionFailure() << "noise model";
  }
  if (a.measurement().size() != b.measurement().size() ||
      !SameBits(a.measurement().data(), b.measurement().data(), a.measurement().size())) {
    return ::testing::AssertionFailure() << "measurement";
  }
  std::mt19937 rng(11);
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<std::vector<double>> states;
    std::vector<const double*> parameters;
    std::vector<Eigen::MatrixXd> ja, jb;
    std::vector<double*> pa, pb;
    for (const factors::BlockSpec& spec : a.blocks()) {
      states.push_back(RandomAmbient(spec, rng));
      ja.emplace_back(a.num_residuals(), spec.dof);
      jb.emplace_back(a.num_residuals(), spec.dof);
    }
    for (size_t i = 0; i < states.size(); ++i) {
      parameters.push_back(states[i].data());
      pa.push_back(ja[i].data());
      pb.push_back(jb[i].data());
    }
    Eigen::VectorXd ra(a.num_residuals()), rb(b.num_residuals());
    const bool oka = a.Evaluate(parameters.data(), ra.data(), pa.data());
    const bool okb = b.Evaluate(parameters.data(), rb.data(), pb.data());
    if (oka != okb || !SameBits(ra, rb)) return ::testing::AssertionFailure() << "residual";
    for (size_t i = 0; i < ja.size(); ++i) {
      if (!SameBits(ja[i], jb[i])) return ::testing::AssertionFailure() << "Jacobian " << i;
    }
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult SameEvent(const TeamEvent& a, const TeamEvent& b) {
  if (Bits(a.time) != Bits(b.time)) {
    return ::testing::AssertionFailure() << "time " << a.time << " vs " << b.time;
  }
  if (a.data.index() != b.data.index()) return ::testing::AssertionFailure() << "kind";
  if (const auto* x = std::get_if<RobotInput>(&a.data)) {
    const auto& y = std::get<RobotInput>(b.data);
    if (x->robot != y.robot || Bits(x->dt) != Bits(y.dt) || x->u.size() != y.u.size() ||
        !SameBits(x->u.data(), y.u.data(), x->u.size())) {
      return ::testing::AssertionFailure() << "input at " << a.time;
    }
  } else if (const auto* m = std::get_if<RobotMeasurement>(&a.data)) {
    const auto& n = std::get<RobotMeasurement>(b.data);
    if (m->observers != n.observers) return ::testing::AssertionFailure() << "observers";
    return SameFactor(*m->factor, *n.factor);
  } else if (std::get<ExchangeSlot>(a.data).index != std::get<ExchangeSlot>(b.data).index) {
    return ::testing::AssertionFailure() << "slot index";
  }
  return ::testing::AssertionSuccess();
}

std::unique_ptr<Trial> S1(int num_robots, double duration_s) {
  datasets::Sim2dConfig config = datasets::Scenario("S1", num_robots);
  config.duration_s = duration_s;
  auto trial = std::make_unique<Sim2dTeamTrial>(datasets::Simulate(config, 3, 0));
  trial->set_key({3, 0});
  return trial;
}

std::unique_ptr<Trial> Miluv0b(double duration_s) {
  datasets::Sim3dConfig config = datasets::Scenario3d("miluv_0b");
  config.duration_s = duration_s;
  auto trial = std::make_unique<Sim3dTeamTrial>(datasets::Simulate(config, 3, 0));
  trial->set_key({3, 0});
  return trial;
}

// A fresh directory under the system's temporary directory, removed with
// what it holds when the test ends.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name)
      : path_((fs::temp_directory_path() /
               ("dclipse_robot_stream_" + name + "_" + std::to_string(::getpid())))
                  .string()) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

StreamedTrial ReadBack(const Trial& trial, const std::string& dir) {
  std::vector<RobotStream> streams;
  for (const std::string& path : WriteRobotStreams(trial, dir)) {
    streams.push_back(ReadRobotStream(path));
  }
  return StreamedTrial(std::move(streams));
}

// ------------------------------------------------------------- factors

TEST(RobotStream, EveryFactorTypeRoundTripsBitForBit) {
  using Eigen::Vector2d;
  using Eigen::Vector3d;
  const lie::BlockKey pose1{1, 0}, pose2{2, 0}, bias1{1, 1, 3};
  Eigen::Matrix3d covariance3;
  covariance3 << 0.1, 1.0 / 3.0, 0.0, 1.0 / 3.0, 2.0, -1e-3, 0.0, -1e-3, 5e-310 + 1.0;
  Eigen::Matrix2d covariance2;
  covariance2 << 1.0 / 7.0, -0.01, -0.01, 0.3;
  const std::vector<std::shared_ptr<const factors::Factor>> factors = {
      std::make_shared<factors::RangeToAnchor<lie::SE2>>(pose1, 1.0 / 3.0, Vector2d(-0.0, 1e300),
                                                         5e-310, Vector2d(0.1, 0.2)),
      std::make_shared<factors::RangeToAnchor<lie::SE3>>(pose2, 2.5, Vector3d(1, 2, M_PI), 0.01,
                                                         Vector3d(0.1, -0.2, 0.3)),
      std::make_shared<factors::RangeToAnchor<lie::SE23>>(pose1, 7.1, Vector3d(-1, 2, 1e-20), 0.04,
                                                          Vector3d(0.17, 0.0, -0.05)),
      std::make_shared<factors::InterRobotRange<lie::SE2>>(pose1, pose2, 0.7, 0.09,
                                                           Vector2d(0.1, 0.0), Vector2d(-0.1, 0.3)),
      std::make_shared<factors::InterRobotRange<lie::SE3>>(
          pose2, pose1, 1.0 / 9.0, 1e-5, Vector3d(0.1, 0.2, 0.3), Vector3d(-0.3, 0.2, -0.1)),
      std::make_shared<factors::InterRobotRange<lie::SE23>>(
          pose1, pose2, 3.3, 0.18 * 0.18, Vector3d(0.13, -0.17, 0.05), Vector3d(-0.16, 0.1, 0.0)),
      std::make_shared<factors::GlobalPosition<lie::SE2>>(pose1, Vector2d(M_E, -M_PI), covariance2,
                                                          Vector2d(0.05, -0.02)),
      std::make_shared<factors::GlobalPosition<lie::SE3>>(pose2, Vector3d(1, 2, 3), covariance3),
      std::make_shared<factors::GlobalPosition<lie::SE23>>(pose1, Vector3d(-1, 0.5, 1.0 / 3.0),
                                                           covariance3, Vector3d(0, 0, 0.1)),
      std::make_shared<factors::Altitude<lie::SE3>>(pose2, 1.25, 0.0025, -0.1 / 3.0),
      std::make_shared<factors::Altitude<lie::SE23>>(pose1, 0.9, 1e-4, 0.0123456789),
      std::make_shared<factors::AltitudeWithBias<lie::SE3>>(pose1, bias1, 1.5, 0.01),
      std::make_shared<factors::AltitudeWithBias<lie::SE23>>(pose2, bias1, -0.4, 1.0 / 3.0),
  };
  RobotStream stream = SplitIntoRobotStreams(*S1(2, 0.1))[0];
  stream.events.clear();
  stream.rounds.clear();
  for (size_t k = 0; k < factors.size(); ++k) {
    StreamEvent event;
    event.sequence = static_cast<long>(k);
    event.event.time = 0.01 * static_cast<double>(k);
    event.event.data = RobotMeasurement{factors[k], {1}};
    stream.events.push_back(event);
  }
  const ScratchDir dir("factors");
  const std::string path = dir.path() + "/robot_1.stream";
  WriteRobotStream(stream, path);
  const RobotStream read = ReadRobotStream(path);
  ASSERT_EQ(read.events.size(), factors.size());
  for (size_t k = 0; k < factors.size(); ++k) {
    const auto& measurement = std::get<RobotMeasurement>(read.events[k].event.data);
    EXPECT_TRUE(SameFactor(*factors[k], *measurement.factor))
        << "factor " << k << " (" << factors[k]->type() << ")";
    EXPECT_EQ(measurement.observers, std::vector<int>{1});
  }
}

TEST(RobotStream, AFactorTheFormatDoesNotHaveIsAnErrorOnWriting) {
  RobotStream stream = SplitIntoRobotStreams(*S1(2, 0.1))[0];
  lie::CompositeState mean;
  mean.Add<lie::SE2>({1, 0}, lie::SE2::Element::Identity());
  StreamEvent prior;
  prior.event.data =
      RobotMeasurement{std::make_shared<factors::Prior>(mean, Eigen::Matrix3d::Identity()), {1}};
  stream.events.clear();
  stream.rounds.clear();
  stream.events.push_back(prior);
  try {
    const ScratchDir dir("prior");
    WriteRobotStream(stream, dir.path() + "/robot_1.stream");
    FAIL() << "a prior was written";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"prior\""), std::string::npos) << e.what();
  }
}

// ------------------------------------------------------------- the team

// The same kind of robot with the same parameters, to the bit.
::testing::AssertionResult SameModel(const consensus::RobotModel& a,
                                     const consensus::RobotModel& b) {
  const auto* pa = dynamic_cast<const consensus::PlanarUnicycleRobot*>(&a);
  const auto* pb = dynamic_cast<const consensus::PlanarUnicycleRobot*>(&b);
  if (pa != nullptr && pb != nullptr) {
    const filters::UnicycleNoise& x = pa->model().noise();
    const filters::UnicycleNoise& y = pb->model().noise();
    if (Bits(x.gyro_std) == Bits(y.gyro_std) && Bits(x.speed_std) == Bits(y.speed_std) &&
        Bits(x.lateral_std) == Bits(y.lateral_std) &&
        SameBits(pa->zero_rmi_variance_rate(), pb->zero_rmi_variance_rate())) {
      return ::testing::AssertionSuccess();
    }
    return ::testing::AssertionFailure() << "planar parameters differ";
  }
  const auto* ia = dynamic_cast<const consensus::ImuRobot*>(&a);
  const auto* ib = dynamic_cast<const consensus::ImuRobot*>(&b);
  if (ia == nullptr || ib == nullptr) return ::testing::AssertionFailure() << "kinds differ";
  const filters::ImuNoise& x = ia->model().noise();
  const filters::ImuNoise& y = ib->model().noise();
  if (Bits(x.gyro_density) == Bits(y.gyro_density) &&
      Bits(x.accel_density) == Bits(y.accel_density) &&
      Bits(x.gyro_bias_walk) == Bits(y.gyro_bias_walk) &&
      Bits(x.accel_bias_walk) == Bits(y.accel_bias_walk) &&
      SameBits(ia->model().gravity(), ib->model().gravity()) &&
      SameBits(ia->zero_rmi_variance_rate(), ib->zero_rmi_variance_rate())) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "IMU parameters differ";
}

void ExpectSameTrial(const Trial& original, const Trial& streamed) {
  ASSERT_EQ(streamed.num_robots(), original.num_robots());
  for (int r = 1; r <= original.num_robots(); ++r) {
    EXPECT_TRUE(SameModel(*original.robot_models()[r - 1], *streamed.robot_models()[r - 1])) << r;
  }
  EXPECT_EQ(streamed.edges(), original.edges());
  EXPECT_EQ(streamed.key().seed, original.key().seed);
  const std::vector<TeamEvent> a = AllEvents(original);
  const std::vector<TeamEvent> b = AllEvents(streamed);
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_TRUE(SameEvent(a[k], b[k])) << "event " << k;
  }
  std::vector<int> all;
  for (int r = 1; r <= original.num_robots(); ++r) {
    all.push_back(r);
    const filters::Belief x = original.InitialBelief({r});
    const filters::Belief y = streamed.InitialBelief({r});
    EXPECT_TRUE(lie::SameState(x.mean, y.mean) && SameBits(x.covariance, y.covariance)) << r;
  }
  const filters::Belief x = original.InitialBelief(all);
  const filters::Belief y = streamed.InitialBelief(all);
  EXPECT_TRUE(lie::SameState(x.mean, y.mean) && SameBits(x.covariance, y.covariance));
}

TEST(RobotStream, TheUnionOfTheRobotsStreamsIsTheTrialsEvents) {
  const std::unique_ptr<Trial> trial = S1(3, 10.0);
  const ScratchDir dir("union_s1");
  ExpectSameTrial(*trial, ReadBack(*trial, dir.path()));
}

TEST(RobotStream, TheUnionOfThe3dRobotsStreamsIsTheTrialsEvents) {
  const std::unique_ptr<Trial> trial = Miluv0b(3.0);
  const ScratchDir dir("union_3d");
  ExpectSameTrial(*trial, ReadBack(*trial, dir.path()));
}

TEST(RobotStream, ARobotsStreamHoldsWhatItSees) {
  const std::unique_ptr<Trial> trial = S1(3, 1.0);
  const std::vector<RobotStream> streams = SplitIntoRobotStreams(*trial);
  ASSERT_EQ(streams.size(), 3u);
  for (const RobotStream& stream : streams) {
    const int r = stream.start.robot;
    EXPECT_EQ(stream.start.initial.mean.Robots(),
              consensus::CommGraph(3, trial->edges()).FullState(r));
    long inputs = 0, slots = 0;
    for (const StreamEvent& e : stream.events) {
      if (const auto* input = std::get_if<RobotInput>(&e.event.data)) {
        EXPECT_EQ(input->robot, r);
        ++inputs;
      } else if (const auto* m = std::get_if<RobotMeasurement>(&e.event.data)) {
        EXPECT_NE(std::find(m->observers.begin(), m->observers.end(), r), m->observers.end());
      } else {
        ++slots;
      }
    }
    EXPECT_EQ(inputs, 100) << "1 s of 100 Hz odometry";
    EXPECT_EQ(slots, 10) << "1 s of 10 Hz slots";
    // The team's RMI rounds, the same in every stream: each before an
    // inter-robot measurement of some robot at an instant with no slot.
    EXPECT_FALSE(stream.rounds.empty());
    ASSERT_EQ(stream.rounds.size(), streams[0].rounds.size());
    for (size_t k = 0; k < stream.rounds.size(); ++k) {
      EXPECT_EQ(stream.rounds[k].sequence, streams[0].rounds[k].sequence);
      EXPECT_EQ(stream.rounds[k].time, streams[0].rounds[k].time);
    }
  }
  const std::vector<TeamEvent> events = AllEvents(*trial);
  for (const RmiRound& round : streams[0].rounds) {
    const auto* m = std::get_if<RobotMeasurement>(&events.at(round.sequence).data);
    ASSERT_NE(m, nullptr) << "round before event " << round.sequence;
    EXPECT_EQ(m->factor->type(), "inter_robot_range");
    EXPECT_EQ(events[round.sequence].time, round.time);
  }
}

struct EstimatorCase {
  std::string scenario;
  std::string estimator;
  // Consensus messages lost with this probability, drawn from the trial's
  // key (which the streams carry).
  double loss = 0.0;
};

void PrintTo(const EstimatorCase& c, std::ostream* out) {
  *out << c.scenario << " " << c.estimator;
}

class StreamedEstimatorTest : public ::testing::TestWithParam<EstimatorCase> {};

TEST_P(StreamedEstimatorTest, TheStreamsGiveTheTrialsBeliefsBitForBit) {
  const EstimatorCase c = GetParam();
  const bool planar = c.scenario == "S1";
  const std::unique_ptr<Trial> trial = planar ? S1(3, 10.0) : Miluv0b(5.0);
  const ScratchDir dir("estimator");
  const StreamedTrial streamed = ReadBack(*trial, dir.path());
  const std::vector<double> eval_times =
      planar ? EvaluationTimes(10.0, 100.0, 50.0) : EvaluationTimes(5.0, 200.0, 4.0);
  consensus::LossProbabilities loss;
  loss.consensus = c.loss;
  const auto estimator = DistributedEstimator::Make(c.estimator, {}, {}, {}, loss);
  const EstimatorOutput a = estimator->Run(*trial, eval_times);
  const EstimatorOutput b = estimator->Run(streamed, eval_times);
  EXPECT_GT(a.communication.exchanges, 0);
  EXPECT_EQ(a.communication.messages, b.communication.messages);
  EXPECT_EQ(a.communication.bytes, b.communication.bytes);
  EXPECT_EQ(a.communication.deliveries_lost, b.communication.deliveries_lost);
  if (c.loss > 0.0) {
    EXPECT_GT(a.communication.deliveries_lost, 0);
  }
  ASSERT_EQ(a.beliefs.size(), b.beliefs.size());
  for (size_t k = 0; k < a.beliefs.size(); ++k) {
    const TrackedBelief& x = a.beliefs[k];
    const TrackedBelief& y = b.beliefs[k];
    ASSERT_EQ(x.mean.size(), y.mean.size());
    for (size_t t = 0; t < x.mean.size(); ++t) {
      ASSERT_TRUE(SameBits(x.mean[t], y.mean[t]) && SameBits(x.covariance[t], y.covariance[t]))
          << "observer " << x.observer << ", target " << x.target << ", time " << eval_times[t];
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Estimators, StreamedEstimatorTest,
                         ::testing::Values(EstimatorCase{"S1", "proposed"},
                                           EstimatorCase{"S1", "sota"},
                                           EstimatorCase{"S1", "proposed", 0.2},
                                           EstimatorCase{"miluv_0b", "proposed"}),
                         [](const ::testing::TestParamInfo<EstimatorCase>& param) {
                           return param.param.scenario + "_" + param.param.estimator +
                                  (param.param.loss > 0.0 ? "_lossy" : "");
                         });

TEST(RobotStream, StreamsThatDisagreeAreRejected) {
  const std::unique_ptr<Trial> trial = S1(3, 0.5);
  std::vector<RobotStream> streams = SplitIntoRobotStreams(*trial);
  {
    std::vector<RobotStream> missing(streams.begin(), streams.begin() + 2);
    missing[1].start.num_robots = 3;
    EXPECT_THROW(StreamedTrial{missing}, std::invalid_argument);
  }
  {
    std::vector<RobotStream> lost = streams;
    // A measurement both robots heard, taken out of one robot's stream.
    auto& events = lost[1].events;
    for (auto it = events.begin(); it != events.end(); ++it) {
      const auto* m = std::get_if<RobotMeasurement>(&it->event.data);
      if (m != nullptr && m->observers.size() == 2) {
        events.erase(it);
        break;
      }
    }
    EXPECT_THROW(StreamedTrial{lost}, std::invalid_argument);
  }
  {
    std::vector<RobotStream> moved = streams;
    std::get<ExchangeSlot>(std::find_if(moved[2].events.begin(), moved[2].events.end(),
                                        [](const StreamEvent& e) {
                                          return std::holds_alternative<ExchangeSlot>(e.event.data);
                                        })
                               ->event.data)
        .index = 99;
    EXPECT_THROW(StreamedTrial{moved}, std::invalid_argument);
  }
  {
    std::vector<RobotStream> skipped = streams;
    skipped[1].rounds.erase(skipped[1].rounds.begin());  // one robot's schedule short
    EXPECT_THROW(StreamedTrial{skipped}, std::invalid_argument);
  }
  EXPECT_NO_THROW(StreamedTrial{streams});
}

// ------------------------------------------------------------- bad input

std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> Split(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> fields;
  for (std::string field; in >> field;) fields.push_back(field);
  return fields;
}

std::string Join(const std::vector<std::string>& fields) {
  std::string line;
  for (const std::string& field : fields) line += (line.empty() ? "" : " ") + field;
  return line;
}

// The index of the first line starting with `prefix` and holding `part`.
size_t Find(const std::vector<std::string>& lines, const std::string& prefix,
            const std::string& part = "") {
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].rfind(prefix, 0) == 0 && lines[i].find(part) != std::string::npos) return i;
  }
  ADD_FAILURE() << "no line " << prefix << " ... " << part;
  return 0;
}

struct BadCase {
  std::string name;
  // Edits the lines of a good stream; returns the (1-based) line the error
  // must name.
  std::function<long(std::vector<std::string>&)> edit;
  std::string field;
  std::string problem;
};

// Sets field `k` of line `i` to `value`; returns the line's number.
long SetField(std::vector<std::string>& lines, size_t i, size_t k, const std::string& value) {
  std::vector<std::string> fields = Split(lines[i]);
  fields.at(k) = value;
  lines[i] = Join(fields);
  return static_cast<long>(i) + 1;
}

// measurement <seq> <t> <n> <observers..> inter_robot_range SE2 <key_i x3> <key_j x3> <range> ..
constexpr size_t kRangeType = 6;  // with two observers
constexpr size_t kRangeKeyI = 8;
constexpr size_t kRangeValue = 14;

std::vector<BadCase> BadCases() {
  const std::string range = "inter_robot_range";
  return {
      {"UnknownFactorType",
       [=](auto& l) { return SetField(l, Find(l, "measurement", range), kRangeType, "bearing"); },
       "type", "unknown factor type \"bearing\""},
      {"UnknownGroup",
       [=](auto& l) { return SetField(l, Find(l, "measurement", range), kRangeType + 1, "SE4"); },
       "group", "unknown group \"SE4\""},
      {"NoGroupOfTheType",
       [=](auto& l) { return SetField(l, Find(l, "measurement", range), kRangeType + 1, "SO2"); },
       "group", "has no group SO2"},
      {"NonFiniteRange",
       [=](auto& l) { return SetField(l, Find(l, "measurement", range), kRangeValue, "nan"); },
       "range", "non-finite value \"nan\""},
      {"InfiniteTime", [](auto& l) { return SetField(l, Find(l, "input"), 2, "inf"); }, "time",
       "non-finite value \"inf\""},
      {"MalformedNumber", [](auto& l) { return SetField(l, Find(l, "input"), 3, "0.01x"); }, "dt",
       "malformed number"},
      {"NonPositiveVariance",
       [=](auto& l) { return SetField(l, Find(l, "measurement", range), kRangeValue + 1, "-1"); },
       "variance", "must be > 0"},
      {"WrongInputSize",
       [](auto& l) {
         const size_t i = Find(l, "input");
         l[i] += " 0.5";
         return SetField(l, i, 4, "3");
       },
       "size", "3 is outside [2, 2]"},
      {"NonPositiveDt", [](auto& l) { return SetField(l, Find(l, "input"), 3, "0"); }, "dt",
       "must be > 0"},
      {"TruncatedRecord",
       [](auto& l) {
         const size_t i = Find(l, "measurement", "inter_robot_range");
         std::vector<std::string> fields = Split(l[i]);
         fields.resize(fields.size() - 2);
         l[i] = Join(fields);
         return static_cast<long>(i) + 1;
       },
       "lever_arm_b[0]", "truncated record"},
      {"ExtraField",
       [](auto& l) {
         const size_t i = Find(l, "slot");
         l[i] += " 7";
         return static_cast<long>(i) + 1;
       },
       "", "extra fields"},
      {"TruncatedFile",
       [](auto& l) {
         l.resize(l.size() - 3);
         return static_cast<long>(l.size());
       },
       "", "the file ends before its \"end\" record"},
      {"WrongEventCount", [](auto& l) { return SetField(l, l.size() - 1, 1, "5"); }, "num_events",
       "outside"},
      {"AfterTheEnd",
       [](auto& l) {
         l.push_back("slot 999999 100 3");
         return static_cast<long>(l.size());
       },
       "", "after the \"end\" record"},
      {"OutOfOrderTimestamp", [](auto& l) { return SetField(l, Find(l, "slot"), 2, "0.001"); },
       "time", "out-of-order timestamp 0.001 s"},
      {"SequenceNotIncreasing", [](auto& l) { return SetField(l, Find(l, "slot"), 1, "0"); },
       "sequence", "does not follow"},
      {"RoundSequenceNotIncreasing", [](auto& l) { return SetField(l, Find(l, "round"), 1, "0"); },
       "sequence", "does not follow"},
      {"RoundOutOfOrderTimestamp",
       [](auto& l) { return SetField(l, Find(l, "round"), 2, "0.001"); }, "time",
       "out-of-order timestamp 0.001 s"},
      {"TruncatedRound",
       [](auto& l) {
         const size_t i = Find(l, "round");
         l[i] = Split(l[i])[0] + " " + Split(l[i])[1];
         return static_cast<long>(i) + 1;
       },
       "time", "truncated record"},
      {"UnknownObserver",
       [=](auto& l) { return SetField(l, Find(l, "measurement", range), 5, "7"); }, "observers[1]",
       "unknown robot id 7 (the team is robots 1..3)"},
      {"UnknownRobotInAKey",
       [=](auto& l) { return SetField(l, Find(l, "measurement", range), kRangeKeyI, "0"); },
       "key_i.robot", "unknown robot id 0"},
      {"UnknownStreamRobot", [](auto& l) { return SetField(l, 1, 1, "4"); }, "robot",
       "unknown robot id 4"},
      {"UnknownEdgeRobot", [](auto& l) { return SetField(l, Find(l, "edge"), 2, "5"); }, "j",
       "unknown robot id 5"},
      {"NotItsMeasurement",
       [=](auto& l) {
         const size_t i = Find(l, "measurement", range);
         SetField(l, i, 4, "2");
         return SetField(l, i, 5, "3");
       },
       "observers", "does not observe"},
      {"UnknownRecord", [](auto& l) { return SetField(l, Find(l, "slot"), 0, "tick"); }, "",
       "unknown record \"tick\""},
      {"UnknownModel", [](auto& l) { return SetField(l, Find(l, "model"), 2, "wheelchair"); },
       "kind", "unknown robot model"},
      {"NegativeNoise", [](auto& l) { return SetField(l, Find(l, "model"), 3, "-0.1"); },
       "gyro_std", "must be >= 0"},
      {"NotAStream", [](auto& l) { return SetField(l, 0, 0, "dclipse.robot_stream.v0"); }, "",
       "not a robot stream"},
      {"RecordOutOfPlace",
       [](auto& l) {
         std::swap(l[1], l[2]);
         return 2L;
       },
       "", "expected a \"robot\" record, found \"team\""},
      {"CovarianceNotSymmetric",
       [](auto& l) { return SetField(l, Find(l, "covariance 0"), 3, "0.5"); }, "covariance",
       "not symmetric"},
      {"BeliefOfAnotherState", [](auto& l) { return SetField(l, Find(l, "block"), 2, "1"); },
       "block", "not robot 1's full state"},
      {"WrongBlockSize", [](auto& l) { return SetField(l, Find(l, "block"), 5, "4"); },
       "ambient_size", "outside [9, 9]"},
      {"EmptyLine",
       [](auto& l) {
         const size_t i = Find(l, "slot");
         l[i] = "";
         return static_cast<long>(i) + 1;
       },
       "", "empty line"},
  };
}

void PrintTo(const BadCase& c, std::ostream* out) { *out << c.name; }

class BadStreamTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadStreamTest, IsTheDocumentedError) {
  const BadCase& bad = GetParam();
  const ScratchDir scratch("bad_" + bad.name);
  const std::string& dir = scratch.path();
  const std::string good = RobotStreamPath(dir, 1);
  WriteRobotStream(SplitIntoRobotStreams(*S1(3, 0.5))[0], good);
  ASSERT_NO_THROW(ReadRobotStream(good));
  std::vector<std::string> lines = Lines(good);
  long line = bad.edit(lines);
  if (bad.name == "CovarianceNotSymmetric" || bad.name == "BeliefOfAnotherState") {
    line = static_cast<long>(Find(lines, "belief")) + 1;  // the belief's record
  }
  const std::string path = dir + "/bad.stream";
  {
    std::ofstream out(path);
    for (const std::string& text : lines) out << text << '\n';
  }
  try {
    ReadRobotStream(path);
    FAIL() << bad.name << " was read";
  } catch (const datasets::DataFileError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.column(), bad.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(bad.problem), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, BadStreamTest, ::testing::ValuesIn(BadCases()),
                         [](const ::testing::TestParamInfo<BadCase>& param) {
                           return param.param.name;
                         });

// The evaluation times beside the streams read back to the bit, and each
// bad file is an error at its line and field.
TEST(RobotStream, EvaluationTimesReadBackAndBadOnesAreErrors) {
  const ScratchDir dir("times");
  const std::string path = EvaluationTimesPath(dir.path());
  const std::vector<double> times = {0.0, 0.25, 1.0 / 3.0, 0.7500000000000001};
  WriteEvaluationTimes(times, path);
  EXPECT_EQ(ReadEvaluationTimes(path), times);
  const std::vector<std::pair<std::string, std::pair<long, std::string>>> bad = {
      {"dclipse.evaluation_times.v0\ntimes 1 0\n", {1, ""}},
      {"dclipse.evaluation_times.v1\n", {1, ""}},  // the file ends after line 1
      {"dclipse.evaluation_times.v1\nstamps 1 0\n", {2, ""}},
      {"dclipse.evaluation_times.v1\ntimes 3 0 1\n", {2, "times[2]"}},
      {"dclipse.evaluation_times.v1\ntimes 2 0 1 2\n", {2, ""}},
      {"dclipse.evaluation_times.v1\ntimes 2 0 nan\n", {2, "times[1]"}},
      {"dclipse.evaluation_times.v1\ntimes 3 0 1 1\n", {2, "times[2]"}},
      {"dclipse.evaluation_times.v1\ntimes 1 0\nmore\n", {3, ""}},
  };
  for (const auto& [text, where] : bad) {
    std::ofstream(path) << text;
    try {
      ReadEvaluationTimes(path);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const datasets::DataFileError& e) {
      EXPECT_EQ(e.line(), where.first) << text << e.what();
      EXPECT_EQ(e.column(), where.second) << text << e.what();
    }
  }
}

TEST(RobotStream, AMissingFileIsAnError) {
  const ScratchDir dir("missing");
  const std::string path = dir.path() + "/robot_9.stream";
  try {
    ReadRobotStream(path);
    FAIL();
  } catch (const datasets::DataFileError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("missing file"), std::string::npos);
  }
}

}  // namespace
}  // namespace dclipse::experiments
