#include "consensus/messages.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include <Eigen/Geometry>

#include "consensus/wire.h"
#include "lie/lie.h"
#include "lie/matrix_checks.h"

namespace dclipse::consensus {
namespace {

using wire::ByteReader;
using wire::ByteWriter;
using wire::kDoubleBytes;
using wire::TriangleSize;

using lie::BlockKey;
using lie::BlockValue;
using lie::GroupKind;
using lie::GroupValue;

// Fixed parts of the encodings (see the header's table).
constexpr std::size_t kHeaderBytes = 1 + 1;                        // version, type
constexpr std::size_t kRmiHeaderBytes = kHeaderBytes + 4 + 8 + 1;  // sender, time, kind
constexpr std::size_t kRmiTimesBytes = 8 + 8;                      // start_time, duration
constexpr std::size_t kPlanarRmiBytes = kRmiHeaderBytes + (3 + 6) * kDoubleBytes + kRmiTimesBytes;
constexpr std::size_t kImuRmiBytes =
    kRmiHeaderBytes + (10 + 120 + 54 + 6 + 3) * kDoubleBytes + kRmiTimesBytes;
constexpr std::size_t kSharedStateHeaderBytes = kHeaderBytes + 4 + 4 + 8 + 4 + 4;
constexpr std::size_t kBlockHeaderBytes = 4 + 4 + 1;
constexpr std::size_t kQuaternionDoubles = 4;
constexpr int kMaxEuclideanSize = std::numeric_limits<std::uint16_t>::max();
constexpr double kQuaternionNormTolerance = 1e-6;
constexpr double kRotationTolerance = 1e-6;

static_assert(static_cast<int>(GroupKind::kSO2) == 0 &&
                  static_cast<int>(GroupKind::kEuclidean) == 5,
              "the wire's group kind byte is GroupKind");

// Payload bytes of a block after its key and kind.
std::size_t BlockPayloadBytes(const BlockValue& value) {
  switch (lie::KindOf(value)) {
    case GroupKind::kSO2:
      return 1 * kDoubleBytes;
    case GroupKind::kSE2:
      return 3 * kDoubleBytes;
    case GroupKind::kSO3:
      return kQuaternionDoubles * kDoubleBytes;
    case GroupKind::kSE3:
      return (kQuaternionDoubles + 3) * kDoubleBytes;
    case GroupKind::kSE23:
      return (kQuaternionDoubles + 6) * kDoubleBytes;
    case GroupKind::kEuclidean:
      return 2 + static_cast<std::size_t>(lie::AmbientSize(value)) * kDoubleBytes;
  }
  return 0;
}

// Throws if the format cannot hold the message (see the header's contract).
void RequireEncodable(const SharedStateMessage& message) {
  const Eigen::MatrixXd& p = message.covariance;
  if (p.rows() != p.cols()) {
    throw std::invalid_argument("Serialize(SharedStateMessage): covariance is " +
                                std::to_string(p.rows()) + "x" + std::to_string(p.cols()) +
                                ", only a square matrix can be sent as its upper triangle");
  }
  if (static_cast<std::uint64_t>(p.rows()) > std::numeric_limits<std::uint32_t>::max() ||
      static_cast<std::uint64_t>(message.mean.NumBlocks()) >
          std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument("Serialize(SharedStateMessage): too many blocks or dimensions");
  }
  for (const auto& block : message.mean.blocks()) {
    if (block.key.step != 0) {
      throw std::invalid_argument("Serialize(SharedStateMessage): block " +
                                  lie::ToString(block.key) +
                                  ": a shared state is about the present, step 0 (the wire "
                                  "format carries no step)");
    }
    if (lie::KindOf(block.value) == GroupKind::kEuclidean &&
        lie::AmbientSize(block.value) > kMaxEuclideanSize) {
      throw std::invalid_argument("Serialize(SharedStateMessage): Euclidean block " +
                                  lie::ToString(block.key) + " has " +
                                  std::to_string(lie::AmbientSize(block.value)) +
                                  " entries, more than the 65535 its u16 size can hold");
    }
  }
}

// Reads the version and type bytes and throws unless they are this format's
// version and `expected`.
void ExpectHeader(ByteReader& in, MessageType expected, const char* expected_name) {
  const std::uint8_t version = in.U8("format version");
  if (version != kWireVersion) {
    in.Fail("wire format version " + std::to_string(version) + ", this build reads version " +
            std::to_string(kWireVersion));
  }
  const std::uint8_t type = in.U8("message type");
  if (type == static_cast<std::uint8_t>(expected)) return;
  if (type == static_cast<std::uint8_t>(MessageType::kRmi) ||
      type == static_cast<std::uint8_t>(MessageType::kSharedState)) {
    in.Fail("expected message type " + std::to_string(static_cast<int>(expected)) + " (" +
            expected_name + "), got " + std::to_string(type) + " (" +
            (type == static_cast<std::uint8_t>(MessageType::kRmi) ? "RMI" : "shared state") + ")");
  }
  in.Fail("unknown message type " + std::to_string(type));
}

void WriteHeader(ByteWriter& out, MessageType type) {
  out.U8(kWireVersion);
  out.U8(static_cast<std::uint8_t>(type));
}

double Heading(const Eigen::Matrix2d& c) { return std::atan2(c(1, 0), c(0, 0)); }

// Unit quaternion (w, x, y, z) of a rotation, with w >= 0.
Eigen::Vector4d ToQuaternion(const Eigen::Matrix3d& c) {
  Eigen::Quaterniond q(c);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

// The rotation of a wire quaternion: renormalized if finite (and then within
// kQuaternionNormTolerance of unit), as it is otherwise (so that non-finite
// entries reach Check). `what` names the value in the error.
Eigen::Matrix3d FromQuaternion(const Eigen::Vector4d& wxyz, const std::string& what,
                               const ByteReader& reader) {
  Eigen::Quaterniond q(wxyz(0), wxyz(1), wxyz(2), wxyz(3));
  if (!lie::AllFinite(wxyz)) return q.toRotationMatrix();
  const double norm = wxyz.norm();
  if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    std::ostringstream reason;
    reason << "quaternion of " << what << " before byte " << reader.position() << " has norm "
           << norm << ", not 1";
    reader.Fail(reason.str());
  }
  q.coeffs() /= norm;
  return q.toRotationMatrix();
}

// A group element's payload (the header's table), for blocks and RMIs alike.
template <class G>
void WriteElement(const typename G::Element& x, ByteWriter& out) {
  if constexpr (std::is_same_v<G, lie::SO2>) {
    out.F64(Heading(x));
  } else if constexpr (std::is_same_v<G, lie::SE2>) {
    out.F64(Heading(x.template topLeftCorner<2, 2>()));
    out.F64(x(0, 2));
    out.F64(x(1, 2));
  } else if constexpr (std::is_same_v<G, lie::SO3>) {
    out.Doubles(ToQuaternion(x));
  } else if constexpr (std::is_same_v<G, lie::SE3> || std::is_same_v<G, lie::SE23>) {
    out.Doubles(ToQuaternion(x.template topLeftCorner<3, 3>()));
    for (int k = 3; k < G::kMatrixSize; ++k) out.Doubles(x.col(k).template head<3>());
  } else {
    out.U16(static_cast<std::uint16_t>(x.size()));
    out.Doubles(x);
  }
}

template <class G>
typename G::Element ReadElement(const std::string& what, ByteReader& in) {
  if constexpr (std::is_same_v<G, lie::SO2>) {
    return lie::Rotation2(in.F64("SO2 angle"));
  } else if constexpr (std::is_same_v<G, lie::SE2>) {
    const Eigen::Vector3d pose = in.Doubles<3>("SE2 (heading, x, y)");
    return lie::SE2::Make(pose(0), pose.tail<2>());
  } else if constexpr (std::is_same_v<G, lie::SO3>) {
    return FromQuaternion(in.Doubles<4>("SO3 quaternion"), what, in);
  } else if constexpr (std::is_same_v<G, lie::SE3> || std::is_same_v<G, lie::SE23>) {
    // A homogeneous element [[C, t_1 .. t_K], [0, I]] from C and its columns.
    typename G::Element x = G::Identity();
    x.template topLeftCorner<3, 3>() = FromQuaternion(in.Doubles<4>("quaternion"), what, in);
    for (int k = 3; k < G::kMatrixSize; ++k) {
      x.col(k).template head<3>() = in.Doubles<3>("translation");
    }
    return x;
  } else {
    const std::uint16_t size = in.U16("Euclidean size");
    in.Need(size * kDoubleBytes, "Euclidean entries");
    Eigen::VectorXd x(size);
    for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = in.F64("Euclidean entries");
    return x;
  }
}

void WriteBlock(const BlockKey& key, const BlockValue& value, ByteWriter& out) {
  out.I32(key.robot);
  out.I32(key.part);
  out.U8(static_cast<std::uint8_t>(lie::KindOf(value)));
  std::visit(
      [&out](const auto& v) {
        WriteElement<typename std::decay_t<decltype(v)>::Group>(v.element, out);
      },
      value);
}

// The value of a block whose key and kind were read (kind is valid).
BlockValue ReadBlockValue(GroupKind kind, const BlockKey& key, ByteReader& in) {
  const std::string what = "block " + lie::ToString(key);
  switch (kind) {
    case GroupKind::kSO2:
      return GroupValue<lie::SO2>{ReadElement<lie::SO2>(what, in)};
    case GroupKind::kSE2:
      return GroupValue<lie::SE2>{ReadElement<lie::SE2>(what, in)};
    case GroupKind::kSO3:
      return GroupValue<lie::SO3>{ReadElement<lie::SO3>(what, in)};
    case GroupKind::kSE3:
      return GroupValue<lie::SE3>{ReadElement<lie::SE3>(what, in)};
    case GroupKind::kSE23:
      return GroupValue<lie::SE23>{ReadElement<lie::SE23>(what, in)};
    case GroupKind::kEuclidean:
      return GroupValue<lie::EuclideanX>{ReadElement<lie::EuclideanX>(what, in)};
  }
  in.Fail("unknown group kind");  // not reached: the caller checked the byte
}

// ---- RMI codecs, one per kind ----

void WriteRmiPayload(const factors::Se2Rmi& rmi, ByteWriter& out) {
  WriteElement<lie::SE2>(rmi.delta, out);
  out.UpperTriangle(rmi.covariance);
}

void WriteRmiPayload(const factors::ImuRmi& rmi, ByteWriter& out) {
  WriteElement<lie::SE23>(rmi.delta, out);
  out.UpperTriangle(rmi.covariance);
  out.Doubles(rmi.bias_jacobian);  // column by column
  out.Doubles(rmi.bias);
  out.Doubles(rmi.gravity);
}

Rmi ReadRmiPayload(RmiKind kind, ByteReader& in) {
  if (kind == RmiKind::kPlanar) {
    factors::Se2Rmi rmi;
    rmi.delta = ReadElement<lie::SE2>("RMI delta", in);
    rmi.covariance = in.UpperTriangle(3, "covariance");
    return rmi;
  }
  factors::ImuRmi rmi;
  rmi.delta = ReadElement<lie::SE23>("RMI delta", in);
  rmi.covariance = in.UpperTriangle(15, "covariance");
  const Eigen::Matrix<double, 54, 1> h = in.Doubles<54>("bias Jacobian");
  rmi.bias_jacobian = Eigen::Map<const factors::ImuRmi::BiasJacobian>(h.data());
  rmi.bias = in.Doubles<6>("bias");
  rmi.gravity = in.Doubles<3>("gravity");
  return rmi;
}

// ---- Check helpers ----

MessageProblem Problem(const char* reason, const std::string& detail) { return {reason, detail}; }

bool KnownRobot(int id, int num_robots) { return id >= 1 && id <= num_robots; }

MessageProblem UnknownRobot(const char* reason, const std::string& what, int id, int num_robots) {
  return Problem(reason,
                 what + " " + std::to_string(id) + " is not in 1.." + std::to_string(num_robots));
}

MessageProblem NonFiniteTime(const char* what, double value) {
  std::ostringstream detail;
  detail << what << " is " << value;
  return Problem("non_finite", detail.str());
}

// Empty if the rotation is orthonormal with det +1 to kRotationTolerance.
template <class Derived>
std::string RotationProblem(const Eigen::MatrixBase<Derived>& c) {
  const int n = static_cast<int>(c.rows());
  const double orthogonality =
      (c.transpose() * c - Eigen::MatrixXd::Identity(n, n)).cwiseAbs().maxCoeff();
  const double det = c.determinant();
  if (orthogonality <= kRotationTolerance && std::abs(det - 1.0) <= kRotationTolerance) return "";
  std::ostringstream detail;
  detail << "rotation is not orthonormal with det 1: max |C^T C - I| = " << orthogonality
         << ", det = " << det;
  return detail.str();
}

// Empty if the last rows of a homogeneous matrix with a `rotation_size`
// rotation are [0 I].
template <class Derived>
std::string HomogeneousRowsProblem(const Eigen::MatrixBase<Derived>& x, int rotation_size) {
  const int n = static_cast<int>(x.rows());
  const int extra = n - rotation_size;
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(extra, n);
  expected.rightCols(extra).setIdentity();
  if (x.bottomRows(extra) == expected) return "";
  return "last rows are not [0 I]";
}

// Empty if the block holds an element of its group.
std::string GroupProblem(const BlockValue& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using G = typename std::decay_t<decltype(v)>::Group;
        const auto& x = v.element;
        if constexpr (G::kIsVectorSpace) {
          return "";
        } else if constexpr (std::is_same_v<G, lie::SO2> || std::is_same_v<G, lie::SO3>) {
          return RotationProblem(x);
        } else {
          constexpr int kRotationSize = std::is_same_v<G, lie::SE2> ? 2 : 3;
          const std::string rows = HomogeneousRowsProblem(x, kRotationSize);
          if (!rows.empty()) return rows;
          return RotationProblem(x.template topLeftCorner<kRotationSize, kRotationSize>());
        }
      },
      value);
}

// Empty if every entry of x is finite, else non_finite naming `what`.
template <class Derived>
MessageProblem FiniteProblem(const Eigen::DenseBase<Derived>& x, const char* what) {
  if (lie::AllFinite(x)) return {};
  return Problem("non_finite", std::string(what) + " " + lie::CheckFinite(x).detail);
}

// The covariance check's problem under the reason keys receivers count: a
// wrong size is malformed; an asymmetric, indefinite or (RMI) not
// semi-definite covariance is not_positive_definite.
MessageProblem CovarianceProblem(const lie::MatrixProblem& problem) {
  switch (problem.fault) {
    case lie::MatrixFault::kNone:
      return {};
    case lie::MatrixFault::kWrongSize:
      return Problem("malformed", "covariance " + problem.detail);
    case lie::MatrixFault::kNonFinite:
      return Problem("non_finite", "covariance " + problem.detail);
    case lie::MatrixFault::kNotSymmetric:
    case lie::MatrixFault::kNotPositiveDefinite:
    case lie::MatrixFault::kNotPositiveSemidefinite:
      break;
  }
  return Problem("not_positive_definite", "covariance " + problem.detail);
}

}  // namespace

RmiKind KindOf(const Rmi& rmi) {
  return std::holds_alternative<factors::Se2Rmi>(rmi) ? RmiKind::kPlanar : RmiKind::kImu;
}

double StartTime(const Rmi& rmi) {
  return std::visit([](const auto& r) { return r.start_time; }, rmi);
}

double Duration(const Rmi& rmi) {
  return std::visit([](const auto& r) { return r.duration; }, rmi);
}

double EndTime(const Rmi& rmi) { return StartTime(rmi) + Duration(rmi); }

std::size_t SerializedSize(const RmiMessage& message) {
  return KindOf(message.rmi) == RmiKind::kPlanar ? kPlanarRmiBytes : kImuRmiBytes;
}

std::size_t SerializedSize(const SharedStateMessage& message) {
  RequireEncodable(message);
  std::size_t size = kSharedStateHeaderBytes;
  for (const auto& block : message.mean.blocks()) {
    size += kBlockHeaderBytes + BlockPayloadBytes(block.value);
  }
  return size + kDoubleBytes * TriangleSize(static_cast<std::size_t>(message.covariance.rows()));
}

std::vector<std::uint8_t> Serialize(const RmiMessage& message) {
  ByteWriter out(SerializedSize(message));
  WriteHeader(out, MessageType::kRmi);
  out.I32(message.sender);
  out.F64(message.time);
  out.U8(static_cast<std::uint8_t>(KindOf(message.rmi)));
  std::visit([&out](const auto& rmi) { WriteRmiPayload(rmi, out); }, message.rmi);
  out.F64(StartTime(message.rmi));
  out.F64(Duration(message.rmi));
  return out.Take();
}

std::vector<std::uint8_t> Serialize(const SharedStateMessage& message) {
  ByteWriter out(SerializedSize(message));  // checks RequireEncodable
  WriteHeader(out, MessageType::kSharedState);
  out.I32(message.sender);
  out.I32(message.partner);
  out.F64(message.time);
  out.U32(static_cast<std::uint32_t>(message.mean.NumBlocks()));
  out.U32(static_cast<std::uint32_t>(message.covariance.rows()));
  for (const auto& block : message.mean.blocks()) WriteBlock(block.key, block.value, out);
  out.UpperTriangle(message.covariance);
  return out.Take();
}

RmiMessage DeserializeRmi(const std::vector<std::uint8_t>& bytes) {
  ByteReader in(bytes, "DeserializeRmi");
  ExpectHeader(in, MessageType::kRmi, "RMI");
  RmiMessage message;
  message.sender = in.I32("sender");
  message.time = in.F64("time");
  const std::size_t kind_position = in.position();
  const std::uint8_t kind = in.U8("RMI kind");
  if (kind != static_cast<std::uint8_t>(RmiKind::kPlanar) &&
      kind != static_cast<std::uint8_t>(RmiKind::kImu)) {
    in.Fail("unknown RMI kind " + std::to_string(kind) + " at byte " +
            std::to_string(kind_position));
  }
  message.rmi = ReadRmiPayload(static_cast<RmiKind>(kind), in);
  const double start_time = in.F64("start_time");
  const double duration = in.F64("duration");
  std::visit(
      [&](auto& rmi) {
        rmi.start_time = start_time;
        rmi.duration = duration;
      },
      message.rmi);
  in.ExpectEnd();
  return message;
}

SharedStateMessage DeserializeSharedState(const std::vector<std::uint8_t>& bytes) {
  ByteReader in(bytes, "DeserializeSharedState");
  ExpectHeader(in, MessageType::kSharedState, "shared state");
  SharedStateMessage message;
  message.sender = in.I32("sender");
  message.partner = in.I32("partner");
  message.time = in.F64("time");
  const std::uint32_t num_blocks = in.U32("number of blocks");
  const std::uint32_t dim = in.U32("covariance dimension");
  for (std::uint32_t b = 0; b < num_blocks; ++b) {
    BlockKey key;
    key.robot = in.I32("block robot");
    key.part = in.I32("block part");
    const std::size_t kind_position = in.position();
    const std::uint8_t kind = in.U8("group kind");
    if (kind > static_cast<std::uint8_t>(GroupKind::kEuclidean)) {
      in.Fail("unknown group kind " + std::to_string(kind) + " of block " + lie::ToString(key) +
              " at byte " + std::to_string(kind_position));
    }
    if (message.mean.Contains(key)) {
      in.Fail("duplicate block " + lie::ToString(key) + " before byte " +
              std::to_string(kind_position));
    }
    message.mean.AddValue(key, ReadBlockValue(static_cast<GroupKind>(kind), key, in));
  }
  message.covariance = in.UpperTriangle(dim, "covariance");
  in.ExpectEnd();
  return message;
}

namespace {

// The kind-specific checks of an RMI: its increment finite and on its group,
// its extra fields finite.
MessageProblem CheckPayload(const factors::Se2Rmi& rmi) {
  const MessageProblem finite = FiniteProblem(rmi.delta, "delta");
  if (!finite.ok()) return finite;
  const std::string group = GroupProblem(BlockValue(GroupValue<lie::SE2>{rmi.delta}));
  if (!group.empty()) return Problem("not_on_group", "delta: " + group);
  return {};
}

MessageProblem CheckPayload(const factors::ImuRmi& rmi) {
  MessageProblem finite = FiniteProblem(rmi.delta, "delta");
  if (finite.ok()) finite = FiniteProblem(rmi.bias_jacobian, "bias Jacobian");
  if (finite.ok()) finite = FiniteProblem(rmi.bias, "bias");
  if (finite.ok()) finite = FiniteProblem(rmi.gravity, "gravity");
  if (!finite.ok()) return finite;
  const std::string group = GroupProblem(BlockValue(GroupValue<lie::SE23>{rmi.delta}));
  if (!group.empty()) return Problem("not_on_group", "delta: " + group);
  return {};
}

}  // namespace

MessageProblem Check(const RmiMessage& message, int num_robots) {
  if (!KnownRobot(message.sender, num_robots)) {
    return UnknownRobot("sender_unknown", "sender", message.sender, num_robots);
  }
  if (!std::isfinite(message.time)) return NonFiniteTime("time", message.time);
  const double start_time = StartTime(message.rmi);
  const double duration = Duration(message.rmi);
  if (!std::isfinite(start_time)) return NonFiniteTime("start_time", start_time);
  if (!std::isfinite(duration)) return NonFiniteTime("duration", duration);
  if (duration < 0.0) {
    std::ostringstream detail;
    detail << "duration " << duration << " is negative";
    return Problem("malformed", detail.str());
  }
  const MessageProblem payload =
      std::visit([](const auto& rmi) { return CheckPayload(rmi); }, message.rmi);
  if (!payload.ok()) return payload;
  // Semi-definite: a zero RMI has a zero or singular covariance.
  return std::visit(
      [](const auto& rmi) {
        return CovarianceProblem(lie::CheckCovariance(rmi.covariance, rmi.covariance.rows(),
                                                      lie::Definiteness::kPositiveSemidefinite));
      },
      message.rmi);
}

MessageProblem Check(const SharedStateMessage& message, int num_robots) {
  if (!KnownRobot(message.sender, num_robots)) {
    return UnknownRobot("sender_unknown", "sender", message.sender, num_robots);
  }
  if (!KnownRobot(message.partner, num_robots)) {
    return UnknownRobot("partner_unknown", "partner", message.partner, num_robots);
  }
  if (message.partner == message.sender) {
    return Problem("partner_unknown",
                   "partner " + std::to_string(message.partner) + " is the sender itself");
  }
  if (!std::isfinite(message.time)) return NonFiniteTime("time", message.time);
  const lie::CompositeState& mean = message.mean;
  if (mean.Dim() == 0) return Problem("malformed", "mean has no tangent dimensions");
  for (const auto& block : mean.blocks()) {
    if (!KnownRobot(block.key.robot, num_robots)) {
      return UnknownRobot("robot_unknown", "block " + lie::ToString(block.key) + ": robot",
                          block.key.robot, num_robots);
    }
  }
  for (const auto& block : mean.blocks()) {
    const Eigen::Map<const Eigen::VectorXd> ambient(lie::AmbientData(block.value),
                                                    lie::AmbientSize(block.value));
    if (!lie::AllFinite(ambient)) {
      return Problem("non_finite", "mean block " + lie::ToString(block.key) + " (" +
                                       lie::GroupName(block.value) + ") " +
                                       lie::CheckFinite(ambient).detail);
    }
  }
  for (const auto& block : mean.blocks()) {
    const std::string group = GroupProblem(block.value);
    if (!group.empty()) {
      return Problem("not_on_group", "mean block " + lie::ToString(block.key) + " (" +
                                         lie::GroupName(block.value) + "): " + group);
    }
  }
  return CovarianceProblem(lie::CheckCovariance(message.covariance, mean.Dim()));
}

}  // namespace dclipse::consensus
