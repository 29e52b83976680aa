// Messages: round trips of every group kind, of a 3-robot SE2 shared state
// and of RMIs (entries to 1e-15, covariances bit-exact); rotations near pi;
// SerializedSize against Serialize and the SE2 size formula; every truncation
// and garbled bytes throw std::invalid_argument with the reason; Check()
// catches each problem.
#include "consensus/messages.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "filters/preintegration.h"
#include "lie/lie.h"

namespace dclipse::consensus {
namespace {

// The planar RMI of a message (the tests' messages are planar).
factors::Se2Rmi& Planar(RmiMessage& message) { return std::get<factors::Se2Rmi>(message.rmi); }
const factors::Se2Rmi& Planar(const RmiMessage& message) {
  return std::get<factors::Se2Rmi>(message.rmi);
}

using lie::BlockKey;
using ::testing::HasSubstr;

constexpr int kNumRobots = 4;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Bytes before the first block of a shared state, and per block before its payload.
constexpr std::size_t kHeaderBytes = 26;
constexpr std::size_t kBlockHeaderBytes = 9;

Eigen::MatrixXd RandomSpd(int n, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) a(i, j) = normal(rng);
  }
  Eigen::MatrixXd p = a * a.transpose() / n + 0.1 * Eigen::MatrixXd::Identity(n, n);
  return 0.5 * (p + p.transpose());
}

SharedStateMessage WithCovariance(lie::CompositeState mean, std::mt19937& rng) {
  SharedStateMessage message;
  message.sender = 2;
  message.partner = 3;
  message.time = 12.345;
  message.covariance = RandomSpd(mean.Dim(), rng);
  message.mean = std::move(mean);
  return message;
}

// One block of every group kind, robots 1..3.
lie::CompositeState EveryKind(std::mt19937& rng) {
  lie::CompositeState state;
  state.Add<lie::SE2>({1, 0}, lie::SE2::Random(rng));
  state.Add<lie::SO2>({1, 1}, lie::SO2::Random(rng));
  state.Add<lie::SO3>({2, 0}, lie::SO3::Random(rng));
  state.Add<lie::SE3>({2, 1}, lie::SE3::Random(rng));
  state.Add<lie::SE23>({3, 0}, lie::SE23::Random(rng));
  state.Add<lie::EuclideanX>({3, 1}, lie::EuclideanX::Random(rng, 6));
  state.Add<lie::EuclideanX>({3, 2}, lie::EuclideanX::Random(rng, 0));
  return state;
}

lie::CompositeState ThreeRobotSe2(std::mt19937& rng) {
  lie::CompositeState state;
  for (int robot = 1; robot <= 3; ++robot) state.Add<lie::SE2>({robot, 0}, lie::SE2::Random(rng));
  return state;
}

RmiMessage ValidRmi() {
  RmiMessage message;
  message.sender = 3;
  message.time = 7.25;
  Planar(message).delta = lie::SE2::Make(0.7, Eigen::Vector2d(1.5, -0.25));
  Planar(message).covariance << 1e-4, 2e-6, -1e-6, 2e-6, 4e-3, 5e-5, -1e-6, 5e-5, 2e-3;
  Planar(message).start_time = 6.75;
  Planar(message).duration = 0.5;
  return message;
}

// An IMU RMI of 40 steps at a non-zero bias, as a robot would send it.
RmiMessage ValidImuRmi() {
  const filters::ImuModel model(filters::ImuNoise{0.01, 0.05, 0.002, 0.02});
  filters::ImuPreintegrator::Bias bias;
  bias << 0.01, -0.02, 0.005, 0.1, -0.05, 0.2;
  filters::ImuPreintegrator preintegrator(model, bias, 2.0);
  for (int k = 0; k < 40; ++k) {
    filters::ImuModel::Input u;
    u << 0.3, -0.2 + 0.01 * k, 0.5, 0.4, 0.1, 9.9 - 0.02 * k;
    preintegrator.Integrate(u, 0.005);
  }
  RmiMessage message;
  message.sender = 2;
  message.time = 2.2;
  message.rmi = preintegrator.rmi();
  return message;
}

Eigen::Map<const Eigen::VectorXd> Ambient(const lie::CompositeState::Block& block) {
  return {lie::AmbientData(block.value), lie::AmbientSize(block.value)};
}

// The decoded message has the sender's fields, keys and groups, mean entries
// to 1e-15 and the very same covariance.
void ExpectSameMessage(const SharedStateMessage& decoded, const SharedStateMessage& original) {
  EXPECT_EQ(decoded.sender, original.sender);
  EXPECT_EQ(decoded.partner, original.partner);
  EXPECT_EQ(decoded.time, original.time);
  ASSERT_TRUE(decoded.mean.SameLayout(original.mean));
  for (int b = 0; b < original.mean.NumBlocks(); ++b) {
    const auto& got = decoded.mean.blocks()[static_cast<std::size_t>(b)];
    const auto& want = original.mean.blocks()[static_cast<std::size_t>(b)];
    EXPECT_EQ(got.key, want.key);
    EXPECT_EQ(lie::KindOf(got.value), lie::KindOf(want.value));
    ASSERT_EQ(lie::AmbientSize(got.value), lie::AmbientSize(want.value));
    const Eigen::VectorXd error = Ambient(got) - Ambient(want);
    if (error.size() > 0) {
      EXPECT_LE(error.cwiseAbs().maxCoeff(), 1e-15)
          << lie::ToString(want.key) << " " << lie::GroupName(want.value);
    }
  }
  EXPECT_TRUE(decoded.covariance == original.covariance);
}

SharedStateMessage RoundTrip(const SharedStateMessage& message) {
  const std::vector<std::uint8_t> bytes = Serialize(message);
  EXPECT_EQ(bytes.size(), SerializedSize(message));
  return DeserializeSharedState(bytes);
}

std::string DeserializeError(const std::vector<std::uint8_t>& bytes, bool rmi) {
  try {
    if (rmi) {
      DeserializeRmi(bytes);
    } else {
      DeserializeSharedState(bytes);
    }
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

double ReadDouble(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  std::uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) bits |= static_cast<std::uint64_t>(bytes[at + i]) << (8 * i);
  double value;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

void WriteDouble(double value, std::vector<std::uint8_t>& bytes, std::size_t at) {
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  for (int i = 0; i < 8; ++i) bytes[at + i] = static_cast<std::uint8_t>(bits >> (8 * i));
}

// ---- Round trips ----

TEST(MessagesTest, EveryGroupKindRoundTrips) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const SharedStateMessage message = WithCovariance(EveryKind(rng), rng);
    ExpectSameMessage(RoundTrip(message), message);
  }
}

TEST(MessagesTest, EachGroupKindAloneRoundTrips) {
  std::mt19937 rng(2);
  const lie::CompositeState every = EveryKind(rng);
  for (const BlockKey& key : every.Keys()) {
    if (every.BlockDim(key) == 0) continue;  // a 0-dimensional state is not a belief
    const SharedStateMessage message = WithCovariance(every.Subset({key}), rng);
    ExpectSameMessage(RoundTrip(message), message);
  }
}

TEST(MessagesTest, ThreeRobotSe2SharedStateRoundTrips) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 1000; ++trial) {
    const SharedStateMessage message = WithCovariance(ThreeRobotSe2(rng), rng);
    const SharedStateMessage decoded = RoundTrip(message);
    ExpectSameMessage(decoded, message);
    EXPECT_EQ(decoded.mean.Dim(), 9);
    EXPECT_TRUE(Check(decoded, kNumRobots).ok());
  }
}

TEST(MessagesTest, RmiRoundTrips) {
  const RmiMessage message = ValidRmi();
  const std::vector<std::uint8_t> bytes = Serialize(message);
  EXPECT_EQ(bytes.size(), 103u);
  EXPECT_EQ(bytes.size(), SerializedSize(message));
  const RmiMessage decoded = DeserializeRmi(bytes);
  EXPECT_EQ(decoded.sender, message.sender);
  EXPECT_EQ(decoded.time, message.time);
  EXPECT_LE((Planar(decoded).delta - Planar(message).delta).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_TRUE(Planar(decoded).covariance == Planar(message).covariance);
  EXPECT_EQ(Planar(decoded).start_time, Planar(message).start_time);
  EXPECT_EQ(Planar(decoded).duration, Planar(message).duration);
  EXPECT_TRUE(Check(decoded, kNumRobots).ok());
}

TEST(MessagesTest, ImuRmiRoundTripsWithItsBiasJacobian) {
  const RmiMessage message = ValidImuRmi();
  const factors::ImuRmi& sent = std::get<factors::ImuRmi>(message.rmi);
  ASSERT_GT(sent.bias_jacobian.cwiseAbs().maxCoeff(), 0.0);
  const std::vector<std::uint8_t> bytes = Serialize(message);
  EXPECT_EQ(bytes.size(), 1575u);
  EXPECT_EQ(bytes.size(), SerializedSize(message));
  EXPECT_EQ(bytes[14], 2);  // RmiKind::kImu
  const RmiMessage decoded = DeserializeRmi(bytes);
  ASSERT_EQ(KindOf(decoded.rmi), RmiKind::kImu);
  const factors::ImuRmi& got = std::get<factors::ImuRmi>(decoded.rmi);
  EXPECT_EQ(decoded.sender, message.sender);
  EXPECT_EQ(decoded.time, message.time);
  // The rotation travels as a quaternion; everything else bit for bit.
  EXPECT_LE((got.delta - sent.delta).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(got.delta.bottomRows(2), sent.delta.bottomRows(2));
  EXPECT_EQ(got.delta.rightCols(2), sent.delta.rightCols(2));
  EXPECT_TRUE(got.covariance == sent.covariance);
  EXPECT_TRUE(got.bias_jacobian == sent.bias_jacobian);
  EXPECT_TRUE(got.bias == sent.bias);
  EXPECT_TRUE(got.gravity == sent.gravity);
  EXPECT_EQ(got.start_time, sent.start_time);
  EXPECT_EQ(got.duration, sent.duration);
  EXPECT_TRUE(Check(decoded, kNumRobots).ok());
  // Every truncation is reported.
  for (std::size_t length = 0; length < bytes.size(); ++length) {
    const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + length);
    EXPECT_THAT(DeserializeError(cut, true), HasSubstr("truncated at byte ")) << length;
  }
}

TEST(MessagesTest, OtherVersionsAndUnknownRmiKindsThrow) {
  std::mt19937 rng(21);
  std::vector<std::uint8_t> state = Serialize(WithCovariance(ThreeRobotSe2(rng), rng));
  std::vector<std::uint8_t> rmi = Serialize(ValidRmi());
  state[0] = rmi[0] = 2;
  EXPECT_THAT(DeserializeError(state, false),
              HasSubstr("wire format version 2, this build reads version 1"));
  EXPECT_THAT(DeserializeError(rmi, true), HasSubstr("wire format version 2"));
  rmi[0] = kWireVersion;
  for (const std::uint8_t kind : std::vector<std::uint8_t>{0, 3, 255}) {
    rmi[14] = kind;
    EXPECT_THAT(DeserializeError(rmi, true),
                HasSubstr("unknown RMI kind " + std::to_string(kind) + " at byte 14"));
  }
}

TEST(MessagesTest, WireIsLittleEndian) {
  RmiMessage message = ValidRmi();
  message.sender = 0x01020304;
  message.time = 1.0;  // 0x3FF0000000000000
  const std::vector<std::uint8_t> bytes = Serialize(message);
  EXPECT_EQ(bytes[0], kWireVersion);
  EXPECT_EQ(bytes[1], 1);  // MessageType::kRmi
  EXPECT_EQ(bytes[2], 0x04);
  EXPECT_EQ(bytes[3], 0x03);
  EXPECT_EQ(bytes[4], 0x02);
  EXPECT_EQ(bytes[5], 0x01);
  const std::vector<std::uint8_t> one = {0, 0, 0, 0, 0, 0, 0xf0, 0x3f};
  EXPECT_EQ(std::vector<std::uint8_t>(bytes.begin() + 6, bytes.begin() + 14), one);
  EXPECT_EQ(bytes[14], 1);                       // RmiKind::kPlanar
  EXPECT_DOUBLE_EQ(ReadDouble(bytes, 15), 0.7);  // heading
}

TEST(MessagesTest, RotationsNearPiRoundTripWithNonNegativeW) {
  std::mt19937 rng(4);
  std::normal_distribution<double> normal;
  const double angles[] = {M_PI, M_PI - 1e-12, M_PI - 1e-9, M_PI - 1e-6, -M_PI + 1e-9, 3.0};
  for (int axis_trial = 0; axis_trial < 50; ++axis_trial) {
    Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
    if (axis_trial < 6)
      axis = (axis_trial % 2 == 0 ? 1.0 : -1.0) * Eigen::Vector3d::Unit(axis_trial / 2);
    axis.normalize();
    for (const double angle : angles) {
      lie::CompositeState state;
      state.Add<lie::SO3>({1, 0}, lie::SO3::Exp(angle * axis));
      lie::SE3::Element se3 = lie::SE3::Identity();
      se3.topLeftCorner<3, 3>() = lie::SO3::Exp(-angle * axis);
      se3.topRightCorner<3, 1>() = Eigen::Vector3d(1.0, -2.0, 3.0);
      state.Add<lie::SE3>({2, 0}, se3);
      lie::SE23::Element se23 = lie::SE23::Identity();
      se23.topLeftCorner<3, 3>() = lie::SO3::Exp(angle * axis);
      se23.topRightCorner<3, 2>() << 0.5, 10.0, -0.5, 20.0, 0.25, -30.0;
      state.Add<lie::SE23>({3, 0}, se23);
      state.Add<lie::SE2>({4, 0}, lie::SE2::Make(angle, Eigen::Vector2d(4.0, -5.0)));
      state.Add<lie::SO2>({4, 1}, lie::Rotation2(-angle));
      const SharedStateMessage message = WithCovariance(state, rng);
      const std::vector<std::uint8_t> bytes = Serialize(message);
      ExpectSameMessage(DeserializeSharedState(bytes), message);
      // Each quaternion's w (the first double after a block's key and kind).
      const std::size_t so3_w = kHeaderBytes + kBlockHeaderBytes;
      const std::size_t se3_w = so3_w + 32 + kBlockHeaderBytes;
      const std::size_t se23_w = se3_w + 56 + kBlockHeaderBytes;
      EXPECT_GE(ReadDouble(bytes, so3_w), 0.0);
      EXPECT_GE(ReadDouble(bytes, se3_w), 0.0);
      EXPECT_GE(ReadDouble(bytes, se23_w), 0.0);
    }
  }
}

TEST(MessagesTest, NegatedQuaternionDecodesToTheSameRotation) {
  std::mt19937 rng(5);
  lie::CompositeState state;
  state.Add<lie::SO3>({1, 0}, lie::SO3::Random(rng));
  const SharedStateMessage message = WithCovariance(state, rng);
  std::vector<std::uint8_t> bytes = Serialize(message);
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t at = kHeaderBytes + kBlockHeaderBytes + 8 * i;
    WriteDouble(-ReadDouble(bytes, at), bytes, at);
  }
  ExpectSameMessage(DeserializeSharedState(bytes), message);
}

TEST(MessagesTest, NonFiniteEntriesTravelAndCheckRejectsThem) {
  std::mt19937 rng(6);
  SharedStateMessage message = WithCovariance(EveryKind(rng), rng);
  message.covariance(4, 2) = message.covariance(2, 4) = kNaN;
  const SharedStateMessage decoded = RoundTrip(message);
  EXPECT_TRUE(std::isnan(decoded.covariance(2, 4)));
  EXPECT_TRUE(std::isnan(decoded.covariance(4, 2)));
  EXPECT_EQ(Check(decoded, kNumRobots).reason, "non_finite");
}

// ---- Sizes ----

TEST(MessagesTest, SerializedSizeMatchesSerialize) {
  std::mt19937 rng(7);
  const lie::CompositeState every = EveryKind(rng);
  // Every non-empty subset of the blocks, in order.
  const std::vector<BlockKey> keys = every.Keys();
  for (unsigned mask = 1; mask < (1u << keys.size()); ++mask) {
    std::vector<BlockKey> subset;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (mask & (1u << i)) subset.push_back(keys[i]);
    }
    const SharedStateMessage message = WithCovariance(every.Subset(subset), rng);
    EXPECT_EQ(SerializedSize(message), Serialize(message).size());
  }
  EXPECT_EQ(SerializedSize(ValidRmi()), Serialize(ValidRmi()).size());
}

TEST(MessagesTest, Se2StateSizeFormula) {
  // header + k (8 + 1 + 24) + 8 n (n + 1) / 2 with n = 3k; header = 26.
  std::mt19937 rng(8);
  // k = 3 (a 3-robot planar team): 485 bytes.
  const std::size_t expected[] = {26, 26 + 33 + 8 * 6, 26 + 66 + 8 * 21, 485, 26 + 132 + 8 * 78};
  for (int k = 0; k <= 4; ++k) {
    lie::CompositeState state;
    for (int robot = 1; robot <= k; ++robot) {
      state.Add<lie::SE2>({robot, 0}, lie::SE2::Random(rng));
    }
    const SharedStateMessage message = WithCovariance(state, rng);
    const std::size_t n = 3 * static_cast<std::size_t>(k);
    EXPECT_EQ(SerializedSize(message), kHeaderBytes + k * (8 + 1 + 24) + 8 * n * (n + 1) / 2);
    EXPECT_EQ(Serialize(message).size(), expected[k]) << "k = " << k;
  }
}

TEST(MessagesTest, SerializeRejectsWhatTheFormatCannotHold) {
  std::mt19937 rng(9);
  SharedStateMessage message = WithCovariance(ThreeRobotSe2(rng), rng);
  message.covariance = Eigen::MatrixXd::Identity(9, 8);
  EXPECT_THROW(Serialize(message), std::invalid_argument);
  EXPECT_THROW(SerializedSize(message), std::invalid_argument);

  lie::CompositeState big;
  big.Add<lie::EuclideanX>({1, 1}, Eigen::VectorXd::Zero(70000));
  SharedStateMessage too_big;
  too_big.mean = big;
  EXPECT_THROW(
      {
        try {
          Serialize(too_big);
        } catch (const std::invalid_argument& e) {
          EXPECT_THAT(e.what(), HasSubstr("65535"));
          throw;
        }
      },
      std::invalid_argument);
}

// A shared state is about the present: a block of a key frame (step != 0)
// is a caller's error, which the format (no step on the wire) cannot carry.
TEST(MessagesTest, SerializeRejectsABlockOfAnotherStep) {
  std::mt19937 rng(10);
  lie::CompositeState mean;
  mean.Add<lie::SE2>({1, 0}, lie::SE2::Random(rng));
  mean.Add<lie::SE2>({2, 0, 3}, lie::SE2::Random(rng));
  const SharedStateMessage message = WithCovariance(mean, rng);
  try {
    Serialize(message);
    ADD_FAILURE() << "Serialize encoded a block of step 3";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("block (robot 2, part 0, step 3)"));
    EXPECT_THAT(e.what(), HasSubstr("present, step 0"));
  }
  EXPECT_THROW(SerializedSize(message), std::invalid_argument);
}

TEST(MessagesTest, MisSizedCovarianceTravelsAndCheckRejectsIt) {
  // The wire carries the covariance's dimension, so a sender's bug reaches
  // the receiver's Check rather than shifting every later byte.
  std::mt19937 rng(10);
  SharedStateMessage message = WithCovariance(ThreeRobotSe2(rng), rng);
  message.covariance = RandomSpd(6, rng);
  const SharedStateMessage decoded = RoundTrip(message);
  EXPECT_EQ(decoded.covariance.rows(), 6);
  const MessageProblem problem = Check(decoded, kNumRobots);
  EXPECT_EQ(problem.reason, "malformed");
  EXPECT_EQ(problem.detail, "covariance must be 9x9, got 6x6");
}

// ---- Malformed input ----

TEST(MessagesTest, EveryTruncationThrows) {
  std::mt19937 rng(11);
  const std::vector<std::uint8_t> state_bytes = Serialize(WithCovariance(EveryKind(rng), rng));
  for (std::size_t length = 0; length < state_bytes.size(); ++length) {
    const std::vector<std::uint8_t> cut(state_bytes.begin(), state_bytes.begin() + length);
    EXPECT_THAT(DeserializeError(cut, false), HasSubstr("truncated at byte ")) << length;
  }
  const std::vector<std::uint8_t> rmi_bytes = Serialize(ValidRmi());
  for (std::size_t length = 0; length < rmi_bytes.size(); ++length) {
    const std::vector<std::uint8_t> cut(rmi_bytes.begin(), rmi_bytes.begin() + length);
    EXPECT_THAT(DeserializeError(cut, true), HasSubstr("truncated at byte ")) << length;
  }
  EXPECT_THAT(DeserializeError({}, true), HasSubstr("truncated at byte 0 reading format version"));
  EXPECT_THAT(
      DeserializeError(std::vector<std::uint8_t>(rmi_bytes.begin(), rmi_bytes.begin() + 39), true),
      HasSubstr("DeserializeRmi: truncated at byte 39 reading covariance"));
}

TEST(MessagesTest, TrailingBytesThrow) {
  std::mt19937 rng(12);
  std::vector<std::uint8_t> bytes = Serialize(WithCovariance(ThreeRobotSe2(rng), rng));
  bytes.push_back(0);
  EXPECT_THAT(DeserializeError(bytes, false), HasSubstr("1 trailing bytes"));
  std::vector<std::uint8_t> rmi = Serialize(ValidRmi());
  rmi.insert(rmi.end(), {1, 2, 3});
  EXPECT_THAT(DeserializeError(rmi, true), HasSubstr("3 trailing bytes after byte 103"));
}

TEST(MessagesTest, WrongOrUnknownTypeByteThrows) {
  std::mt19937 rng(13);
  std::vector<std::uint8_t> state = Serialize(WithCovariance(ThreeRobotSe2(rng), rng));
  std::vector<std::uint8_t> rmi = Serialize(ValidRmi());
  EXPECT_THAT(DeserializeError(state, true), HasSubstr("expected message type 1 (RMI), got 2"));
  EXPECT_THAT(DeserializeError(rmi, false), HasSubstr("expected message type 2"));
  for (const std::uint8_t type : std::vector<std::uint8_t>{0, 3, 9, 255}) {
    state[1] = rmi[1] = type;
    EXPECT_THAT(DeserializeError(state, false),
                HasSubstr("unknown message type " + std::to_string(type)));
    EXPECT_THAT(DeserializeError(rmi, true),
                HasSubstr("unknown message type " + std::to_string(type)));
  }
}

TEST(MessagesTest, UnknownGroupKindThrows) {
  std::mt19937 rng(14);
  std::vector<std::uint8_t> bytes = Serialize(WithCovariance(ThreeRobotSe2(rng), rng));
  const std::size_t kind = kHeaderBytes + 33 + 8;  // the second block's kind byte
  bytes[kind] = 7;
  EXPECT_THAT(DeserializeError(bytes, false),
              HasSubstr("unknown group kind 7 of block (robot 2, part 0) at byte 67"));
}

TEST(MessagesTest, DuplicateKeyAndBadQuaternionThrow) {
  std::mt19937 rng(15);
  std::vector<std::uint8_t> bytes = Serialize(WithCovariance(ThreeRobotSe2(rng), rng));
  bytes[kHeaderBytes + 33] = 1;  // the second block's robot 2 -> 1
  EXPECT_THAT(DeserializeError(bytes, false), HasSubstr("duplicate block (robot 1, part 0)"));

  lie::CompositeState state;
  state.Add<lie::SE3>({1, 0}, lie::SE3::Random(rng));
  bytes = Serialize(WithCovariance(state, rng));
  WriteDouble(0.5 * ReadDouble(bytes, kHeaderBytes + 9), bytes, kHeaderBytes + 9);
  WriteDouble(0.5 * ReadDouble(bytes, kHeaderBytes + 17), bytes, kHeaderBytes + 17);
  WriteDouble(0.5 * ReadDouble(bytes, kHeaderBytes + 25), bytes, kHeaderBytes + 25);
  WriteDouble(0.5 * ReadDouble(bytes, kHeaderBytes + 33), bytes, kHeaderBytes + 33);
  EXPECT_THAT(DeserializeError(bytes, false), HasSubstr("has norm 0.5, not 1"));
}

TEST(MessagesTest, HugeCountsThrowWithoutAllocating) {
  std::mt19937 rng(16);
  std::vector<std::uint8_t> bytes = Serialize(WithCovariance(ThreeRobotSe2(rng), rng));
  std::vector<std::uint8_t> blocks = bytes;
  blocks[18] = blocks[19] = blocks[20] = blocks[21] = 0xff;  // 2^32 - 1 blocks
  EXPECT_THAT(DeserializeError(blocks, false), HasSubstr("DeserializeSharedState: "));
  std::vector<std::uint8_t> dim = bytes;
  dim[22] = dim[23] = dim[24] = dim[25] = 0xff;  // a (2^32 - 1)^2 covariance
  EXPECT_THAT(DeserializeError(dim, false), HasSubstr("truncated at byte 125 reading covariance"));
}

TEST(MessagesTest, GarbledBytesThrowOrDecodeNeverCrash) {
  std::mt19937 rng(17);
  const std::vector<std::uint8_t> state = Serialize(WithCovariance(EveryKind(rng), rng));
  const std::vector<std::uint8_t> rmi = Serialize(ValidRmi());
  for (const auto* original : {&state, &rmi}) {
    const bool is_rmi = original == &rmi;
    for (std::size_t at = 0; at < original->size(); ++at) {
      for (const std::uint8_t value : std::vector<std::uint8_t>{0x00, 0x01, 0x7f, 0x80, 0xff}) {
        std::vector<std::uint8_t> bytes = *original;
        bytes[at] = value;
        // Either a message (whose Check may fail) or std::invalid_argument;
        // anything else escapes and fails the test.
        DeserializeError(bytes, is_rmi);
      }
    }
    // Several random bytes at once, then a random length.
    std::uniform_int_distribution<std::size_t> position(0, original->size() - 1);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int trial = 0; trial < 5000; ++trial) {
      std::vector<std::uint8_t> bytes = *original;
      for (int k = 0; k < 1 + trial % 4; ++k)
        bytes[position(rng)] = static_cast<std::uint8_t>(byte(rng));
      bytes.resize(trial % 3 == 0 ? position(rng) : bytes.size());
      DeserializeError(bytes, is_rmi);
    }
  }
}

// ---- Check ----

TEST(MessagesTest, CheckAcceptsValidMessages) {
  std::mt19937 rng(18);
  const SharedStateMessage every = WithCovariance(EveryKind(rng), rng);
  EXPECT_TRUE(Check(every, kNumRobots).ok()) << Check(every, kNumRobots).detail;
  EXPECT_TRUE(Check(ValidRmi(), kNumRobots).ok());
  // The zero RMI over an empty interval has a zero covariance.
  RmiMessage zero = ValidRmi();
  zero.rmi = filters::UnicyclePreintegrator::Zero(3.0, 0.0, Eigen::Vector3d(0.01, 1.0, 1.0));
  EXPECT_TRUE(Check(zero, kNumRobots).ok()) << Check(zero, kNumRobots).detail;
  // A zero RMI with no heading variance has a singular, semi-definite covariance.
  zero.rmi = filters::UnicyclePreintegrator::Zero(3.0, 2.0, Eigen::Vector3d(0.0, 1.0, 1.0));
  EXPECT_TRUE(Check(zero, kNumRobots).ok()) << Check(zero, kNumRobots).detail;
}

TEST(MessagesTest, CheckCatchesUnknownRobots) {
  std::mt19937 rng(19);
  const SharedStateMessage valid = WithCovariance(ThreeRobotSe2(rng), rng);
  for (const int sender : {0, kNumRobots + 1}) {
    SharedStateMessage message = valid;
    message.sender = sender;
    const MessageProblem problem = Check(message, kNumRobots);
    EXPECT_EQ(problem.reason, "sender_unknown");
    EXPECT_EQ(problem.detail, "sender " + std::to_string(sender) + " is not in 1..4");
    RmiMessage rmi = ValidRmi();
    rmi.sender = sender;
    EXPECT_EQ(Check(rmi, kNumRobots).reason, "sender_unknown");
  }
  for (const int partner : {0, kNumRobots + 1, valid.sender}) {
    SharedStateMessage message = valid;
    message.partner = partner;
    EXPECT_EQ(Check(message, kNumRobots).reason, "partner_unknown") << partner;
  }
  SharedStateMessage pair_of_two = valid;  // robot 3's block in a team of 2
  pair_of_two.partner = 1;
  EXPECT_EQ(Check(pair_of_two, 2).reason, "robot_unknown");
  EXPECT_THAT(Check(pair_of_two, 2).detail, HasSubstr("(robot 3, part 0): robot 3 is not in 1..2"));
}

TEST(MessagesTest, CheckCatchesNonFiniteValues) {
  std::mt19937 rng(20);
  const SharedStateMessage valid = WithCovariance(EveryKind(rng), rng);
  SharedStateMessage mean_nan = valid;
  lie::SE3::Element se3 = mean_nan.mean.Get<lie::SE3>({2, 1});
  se3(1, 3) = kNaN;
  mean_nan.mean.Set<lie::SE3>({2, 1}, se3);
  EXPECT_EQ(Check(mean_nan, kNumRobots).reason, "non_finite");
  EXPECT_THAT(Check(mean_nan, kNumRobots).detail, HasSubstr("(robot 2, part 1) (SE3)"));

  SharedStateMessage covariance_nan = valid;
  covariance_nan.covariance(3, 3) = kNaN;
  EXPECT_EQ(Check(covariance_nan, kNumRobots).reason, "non_finite");

  SharedStateMessage time_inf = valid;
  time_inf.time = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Check(time_inf, kNumRobots).reason, "non_finite");

  RmiMessage rmi = ValidRmi();
  rmi.time = kNaN;
  EXPECT_EQ(Check(rmi, kNumRobots).reason, "non_finite");
  rmi = ValidRmi();
  Planar(rmi).start_time = kNaN;
  EXPECT_EQ(Check(rmi, kNumRobots).reason, "non_finite");
  rmi = ValidRmi();
  Planar(rmi).duration = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Check(rmi, kNumRobots).reason, "non_finite");
  rmi = ValidRmi();
  Planar(rmi).delta(0, 2) = kNaN;
  EXPECT_EQ(Check(rmi, kNumRobots).reason, "non_finite");
  rmi = ValidRmi();
  Planar(rmi).covariance(1, 1) = kNaN;
  EXPECT_EQ(Check(rmi, kNumRobots).reason, "non_finite");
}

TEST(MessagesTest, CheckCatchesBadImuRmis) {
  const auto imu = [](RmiMessage& message) -> factors::ImuRmi& {
    return std::get<factors::ImuRmi>(message.rmi);
  };
  const auto expect = [](const RmiMessage& message, const char* reason, const char* detail) {
    const MessageProblem problem = Check(message, kNumRobots);
    EXPECT_EQ(problem.reason, reason) << detail;
    EXPECT_THAT(problem.detail, HasSubstr(detail));
  };
  RmiMessage rmi = ValidImuRmi();
  ASSERT_TRUE(Check(rmi, kNumRobots).ok());
  imu(rmi).bias_jacobian(4, 2) = kNaN;
  expect(rmi, "non_finite", "bias Jacobian");
  rmi = ValidImuRmi();
  imu(rmi).bias(5) = kNaN;
  expect(rmi, "non_finite", "bias has");
  rmi = ValidImuRmi();
  imu(rmi).gravity(2) = std::numeric_limits<double>::infinity();
  expect(rmi, "non_finite", "gravity");
  rmi = ValidImuRmi();
  imu(rmi).delta(3, 4) = 0.5;  // a homogeneous row
  expect(rmi, "not_on_group", "last rows");
  rmi = ValidImuRmi();
  imu(rmi).delta.topLeftCorner<3, 3>() *= 1.01;
  expect(rmi, "not_on_group", "orthonormal");
  rmi = ValidImuRmi();
  imu(rmi).covariance(12, 12) = -1.0;
  expect(rmi, "not_positive_definite", "semi-definite");
  rmi = ValidImuRmi();
  imu(rmi).duration = -0.01;
  expect(rmi, "malformed", "negative");
}

TEST(MessagesTest, CheckCatchesBadCovariances) {
  std::mt19937 rng(21);
  const SharedStateMessage valid = WithCovariance(ThreeRobotSe2(rng), rng);

  SharedStateMessage asymmetric = valid;
  asymmetric.covariance(0, 5) += 1e-6 * asymmetric.covariance.cwiseAbs().maxCoeff();
  EXPECT_EQ(Check(asymmetric, kNumRobots).reason, "not_positive_definite");
  EXPECT_THAT(Check(asymmetric, kNumRobots).detail, HasSubstr("not symmetric"));
  SharedStateMessage nearly_symmetric = valid;
  nearly_symmetric.covariance(0, 5) += 1e-12 * nearly_symmetric.covariance.cwiseAbs().maxCoeff();
  EXPECT_TRUE(Check(nearly_symmetric, kNumRobots).ok());

  SharedStateMessage indefinite = valid;
  indefinite.covariance(4, 4) = -0.01;
  EXPECT_EQ(Check(indefinite, kNumRobots).reason, "not_positive_definite");
  EXPECT_THAT(Check(indefinite, kNumRobots).detail, HasSubstr("Cholesky failed"));
  SharedStateMessage singular = valid;
  singular.covariance.setZero();
  EXPECT_EQ(Check(singular, kNumRobots).reason, "not_positive_definite");

  // Within the symmetry tolerance, definiteness is that of (P + P^T) / 2:
  // singular here, though the lower triangle alone would factor.
  SharedStateMessage singular_symmetric_part = valid;
  singular_symmetric_part.covariance.setIdentity();
  singular_symmetric_part.covariance(0, 1) = 1.0 + std::ldexp(1.0, -33);
  singular_symmetric_part.covariance(1, 0) = 1.0 - std::ldexp(1.0, -33);
  EXPECT_EQ(Check(singular_symmetric_part, kNumRobots).reason, "not_positive_definite");
  EXPECT_THAT(Check(singular_symmetric_part, kNumRobots).detail, HasSubstr("Cholesky failed"));

  SharedStateMessage wrong_size = valid;
  wrong_size.covariance = RandomSpd(6, rng);
  EXPECT_EQ(Check(wrong_size, kNumRobots).reason, "malformed");
  EXPECT_EQ(Check(wrong_size, kNumRobots).detail, "covariance must be 9x9, got 6x6");
  wrong_size.covariance = Eigen::MatrixXd::Identity(9, 8);
  EXPECT_EQ(Check(wrong_size, kNumRobots).detail, "covariance must be 9x9, got 9x8");

  SharedStateMessage empty;
  empty.sender = 1;
  empty.partner = 2;
  EXPECT_EQ(Check(empty, kNumRobots).reason, "malformed");

  RmiMessage rmi_asymmetric = ValidRmi();
  Planar(rmi_asymmetric).covariance(0, 2) += 1e-6;
  EXPECT_EQ(Check(rmi_asymmetric, kNumRobots).reason, "not_positive_definite");
  RmiMessage rmi_indefinite = ValidRmi();
  Planar(rmi_indefinite).covariance(2, 2) = -1e-3;
  EXPECT_EQ(Check(rmi_indefinite, kNumRobots).reason, "not_positive_definite");
  EXPECT_THAT(Check(rmi_indefinite, kNumRobots).detail, HasSubstr("semi-definite"));
}

TEST(MessagesTest, CheckCatchesNegativeDurationAndElementsOffTheGroup) {
  RmiMessage negative = ValidRmi();
  Planar(negative).duration = -0.1;
  EXPECT_EQ(Check(negative, kNumRobots).reason, "malformed");
  EXPECT_EQ(Check(negative, kNumRobots).detail, "duration -0.1 is negative");

  RmiMessage scaled = ValidRmi();
  Planar(scaled).delta.topLeftCorner<2, 2>() *= 1.01;
  EXPECT_EQ(Check(scaled, kNumRobots).reason, "not_on_group");

  std::mt19937 rng(22);
  SharedStateMessage message = WithCovariance(EveryKind(rng), rng);
  lie::SE23::Element se23 = message.mean.Get<lie::SE23>({3, 0});
  se23(4, 3) = 0.5;  // a Galilean time entry, not SE_2(3)
  message.mean.Set<lie::SE23>({3, 0}, se23);
  EXPECT_EQ(Check(message, kNumRobots).reason, "not_on_group");
  EXPECT_THAT(Check(message, kNumRobots).detail, HasSubstr("(robot 3, part 0) (SE23)"));

  message = WithCovariance(EveryKind(rng), rng);
  message.mean.Set<lie::SO3>({2, 0}, -lie::SO3::Identity());  // a reflection, det -1
  EXPECT_EQ(Check(message, kNumRobots).reason, "not_on_group");
}

}  // namespace
}  // namespace dclipse::consensus
