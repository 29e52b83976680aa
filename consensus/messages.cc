#include "consensus/messages.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "lie/lie.h"

namespace dclipse::consensus {
namespace {

using lie::BlockKey;
using lie::BlockValue;
using lie::GroupKind;
using lie::GroupValue;

// Fixed parts of the encodings (see the header's table).
constexpr std::size_t kDoubleBytes = 8;
constexpr std::size_t kRmiBytes = 1 + 4 + 8 + 3 * 8 + 6 * 8 + 8 + 8;
constexpr std::size_t kSharedStateHeaderBytes = 1 + 4 + 4 + 8 + 4 + 4;
constexpr std::size_t kBlockHeaderBytes = 4 + 4 + 1;
constexpr std::size_t kQuaternionDoubles = 4;
constexpr int kMaxEuclideanSize = std::numeric_limits<std::uint16_t>::max();
constexpr double kQuaternionNormTolerance = 1e-6;
constexpr double kRotationTolerance = 1e-6;
constexpr double kSymmetryTolerance = 1e-9;
constexpr double kSemiDefiniteTolerance = 1e-12;

static_assert(static_cast<int>(GroupKind::kSO2) == 0 &&
                  static_cast<int>(GroupKind::kEuclidean) == 5,
              "the wire's group kind byte is GroupKind");

std::size_t TriangleSize(std::size_t n) { return n * (n + 1) / 2; }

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
    if (lie::KindOf(block.value) == GroupKind::kEuclidean &&
        lie::AmbientSize(block.value) > kMaxEuclideanSize) {
      throw std::invalid_argument("Serialize(SharedStateMessage): Euclidean block " +
                                  lie::ToString(block.key) + " has " +
                                  std::to_string(lie::AmbientSize(block.value)) +
                                  " entries, more than the 65535 its u16 size can hold");
    }
  }
}

// Appends little-endian fields to a buffer reserved to the message's size.
class ByteWriter {
 public:
  explicit ByteWriter(std::size_t size) { bytes_.reserve(size); }

  void U8(std::uint8_t value) { bytes_.push_back(value); }
  void U16(std::uint16_t value) { Unsigned(value, 2); }
  void U32(std::uint32_t value) { Unsigned(value, 4); }
  void I32(std::int32_t value) {
    std::uint32_t bits;
    std::memcpy(&bits, &value, sizeof(bits));
    Unsigned(bits, 4);
  }
  void F64(double value) {
    static_assert(sizeof(double) == 8 && std::numeric_limits<double>::is_iec559,
                  "the wire format sends IEEE-754 doubles");
    std::uint64_t bits;
    std::memcpy(&bits, &value, sizeof(bits));
    Unsigned(bits, 8);
  }
  template <class Derived>
  void Doubles(const Eigen::MatrixBase<Derived>& values) {
    for (Eigen::Index i = 0; i < values.size(); ++i) F64(values(i));
  }
  // The upper triangle of a square matrix, row by row.
  void UpperTriangle(const Eigen::Ref<const Eigen::MatrixXd>& p) {
    for (Eigen::Index i = 0; i < p.rows(); ++i) {
      for (Eigen::Index j = i; j < p.cols(); ++j) F64(p(i, j));
    }
  }

  std::vector<std::uint8_t> Take() { return std::move(bytes_); }

 private:
  void Unsigned(std::uint64_t value, int num_bytes) {
    for (int i = 0; i < num_bytes; ++i) {
      bytes_.push_back(static_cast<std::uint8_t>((value >> (8 * i)) & 0xffu));
    }
  }

  std::vector<std::uint8_t> bytes_;
};

// Reads little-endian fields, checking every read against the input's end.
class ByteReader {
 public:
  ByteReader(const std::vector<std::uint8_t>& bytes, const char* function)
      : bytes_(bytes), function_(function) {}

  std::size_t position() const { return position_; }
  std::size_t remaining() const { return bytes_.size() - position_; }

  [[noreturn]] void Fail(const std::string& reason) const {
    throw std::invalid_argument(std::string(function_) + ": " + reason);
  }

  // Throws unless `num_bytes` more bytes are available for `field`.
  void Need(std::size_t num_bytes, const char* field) const {
    if (num_bytes > remaining()) {
      Fail("truncated at byte " + std::to_string(position_) + " reading " + field + " (" +
           std::to_string(num_bytes) + " bytes needed, " + std::to_string(remaining()) +
           " left of " + std::to_string(bytes_.size()) + ")");
    }
  }

  std::uint8_t U8(const char* field) { return static_cast<std::uint8_t>(Unsigned(1, field)); }
  std::uint16_t U16(const char* field) { return static_cast<std::uint16_t>(Unsigned(2, field)); }
  std::uint32_t U32(const char* field) { return static_cast<std::uint32_t>(Unsigned(4, field)); }
  std::int32_t I32(const char* field) {
    const auto bits = static_cast<std::uint32_t>(Unsigned(4, field));
    std::int32_t value;
    std::memcpy(&value, &bits, sizeof(value));
    return value;
  }
  double F64(const char* field) {
    const std::uint64_t bits = Unsigned(8, field);
    double value;
    std::memcpy(&value, &bits, sizeof(value));
    return value;
  }
  template <int N>
  Eigen::Matrix<double, N, 1> Doubles(const char* field) {
    Need(N * kDoubleBytes, field);
    Eigen::Matrix<double, N, 1> values;
    for (int i = 0; i < N; ++i) values(i) = F64(field);
    return values;
  }
  // An n x n symmetric matrix from its upper triangle; checks the input holds
  // it before allocating.
  Eigen::MatrixXd UpperTriangle(std::uint32_t n, const char* field) {
    const std::uint64_t entries = TriangleSize(n);  // n < 2^32: no overflow
    if (entries > remaining() / kDoubleBytes) {
      Fail("truncated at byte " + std::to_string(position_) + " reading " + field + ": " +
           std::to_string(n) + "x" + std::to_string(n) + " needs " + std::to_string(entries) +
           " doubles, " + std::to_string(remaining()) + " bytes left of " +
           std::to_string(bytes_.size()));
    }
    Eigen::MatrixXd p(n, n);
    for (Eigen::Index i = 0; i < p.rows(); ++i) {
      for (Eigen::Index j = i; j < p.cols(); ++j) p(i, j) = p(j, i) = F64(field);
    }
    return p;
  }

  // Reads the type byte and throws unless it is `expected`.
  void ExpectType(MessageType expected, const char* expected_name) {
    const std::uint8_t type = U8("message type");
    if (type == static_cast<std::uint8_t>(expected)) return;
    if (type == static_cast<std::uint8_t>(MessageType::kRmi) ||
        type == static_cast<std::uint8_t>(MessageType::kSharedState)) {
      Fail("expected message type " + std::to_string(static_cast<int>(expected)) + " (" +
           expected_name + "), got " + std::to_string(type) + " (" +
           (type == static_cast<std::uint8_t>(MessageType::kRmi) ? "RMI" : "shared state") + ")");
    }
    Fail("unknown message type " + std::to_string(type));
  }

  void ExpectEnd() const {
    if (remaining() != 0) {
      Fail(std::to_string(remaining()) + " trailing bytes after byte " + std::to_string(position_) +
           " of " + std::to_string(bytes_.size()));
    }
  }

 private:
  std::uint64_t Unsigned(int num_bytes, const char* field) {
    Need(static_cast<std::size_t>(num_bytes), field);
    std::uint64_t value = 0;
    for (int i = 0; i < num_bytes; ++i) {
      value |= static_cast<std::uint64_t>(bytes_[position_ + static_cast<std::size_t>(i)])
               << (8 * i);
    }
    position_ += static_cast<std::size_t>(num_bytes);
    return value;
  }

  const std::vector<std::uint8_t>& bytes_;
  const char* function_;
  std::size_t position_ = 0;
};

double Heading(const Eigen::Matrix2d& c) { return std::atan2(c(1, 0), c(0, 0)); }

// Unit quaternion (w, x, y, z) of a rotation, with w >= 0.
Eigen::Vector4d ToQuaternion(const Eigen::Matrix3d& c) {
  Eigen::Quaterniond q(c);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

// The rotation of a wire quaternion: renormalized if finite (and then within
// kQuaternionNormTolerance of unit), as it is otherwise (so that non-finite
// entries reach Check).
Eigen::Matrix3d FromQuaternion(const Eigen::Vector4d& wxyz, const BlockKey& key,
                               const ByteReader& reader) {
  Eigen::Quaterniond q(wxyz(0), wxyz(1), wxyz(2), wxyz(3));
  if (!wxyz.allFinite()) return q.toRotationMatrix();
  const double norm = wxyz.norm();
  if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    std::ostringstream reason;
    reason << "quaternion of block " << lie::ToString(key) << " before byte " << reader.position()
           << " has norm " << norm << ", not 1";
    reader.Fail(reason.str());
  }
  q.coeffs() /= norm;
  return q.toRotationMatrix();
}

void WriteBlock(const BlockKey& key, const BlockValue& value, ByteWriter& out) {
  out.I32(key.robot);
  out.I32(key.part);
  out.U8(static_cast<std::uint8_t>(lie::KindOf(value)));
  std::visit(
      [&out](const auto& v) {
        using G = typename std::decay_t<decltype(v)>::Group;
        const auto& x = v.element;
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
      },
      value);
}

// A homogeneous element [[C, t_1 .. t_K], [0, I]] from C and its columns.
template <class G>
typename G::Element Homogeneous(const Eigen::Matrix3d& c, ByteReader& in) {
  typename G::Element x = G::Identity();
  x.template topLeftCorner<3, 3>() = c;
  for (int k = 3; k < G::kMatrixSize; ++k) {
    x.col(k).template head<3>() = in.Doubles<3>("translation");
  }
  return x;
}

BlockValue ReadBlockValue(GroupKind kind, const BlockKey& key, ByteReader& in) {
  switch (kind) {
    case GroupKind::kSO2:
      return GroupValue<lie::SO2>{lie::Rotation2(in.F64("SO2 angle"))};
    case GroupKind::kSE2: {
      const Eigen::Vector3d pose = in.Doubles<3>("SE2 (heading, x, y)");
      return GroupValue<lie::SE2>{lie::SE2::Make(pose(0), pose.tail<2>())};
    }
    case GroupKind::kSO3:
      return GroupValue<lie::SO3>{FromQuaternion(in.Doubles<4>("SO3 quaternion"), key, in)};
    case GroupKind::kSE3: {
      const Eigen::Matrix3d c = FromQuaternion(in.Doubles<4>("SE3 quaternion"), key, in);
      return GroupValue<lie::SE3>{Homogeneous<lie::SE3>(c, in)};
    }
    case GroupKind::kSE23: {
      const Eigen::Matrix3d c = FromQuaternion(in.Doubles<4>("SE23 quaternion"), key, in);
      return GroupValue<lie::SE23>{Homogeneous<lie::SE23>(c, in)};
    }
    case GroupKind::kEuclidean: {
      const std::uint16_t size = in.U16("Euclidean size");
      in.Need(size * kDoubleBytes, "Euclidean entries");
      Eigen::VectorXd x(size);
      for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = in.F64("Euclidean entries");
      return GroupValue<lie::EuclideanX>{x};
    }
  }
  in.Fail("unknown group kind");  // not reached: the caller checked the byte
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

// Empty if P is symmetric to kSymmetryTolerance relative to its largest entry.
std::string SymmetryProblem(const Eigen::MatrixXd& p) {
  const double scale = p.cwiseAbs().maxCoeff();
  const double asymmetry = (p - p.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry <= kSymmetryTolerance * scale) return "";
  std::ostringstream detail;
  detail << "covariance is not symmetric: max |P - P^T| = " << asymmetry << " > "
         << kSymmetryTolerance << " * max |P| = " << kSymmetryTolerance * scale;
  return detail.str();
}

double MinEigenvalue(const Eigen::MatrixXd& p) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(p, Eigen::EigenvaluesOnly);
  return solver.eigenvalues().minCoeff();
}

}  // namespace

std::size_t SerializedSize(const RmiMessage&) { return kRmiBytes; }

std::size_t SerializedSize(const SharedStateMessage& message) {
  RequireEncodable(message);
  std::size_t size = kSharedStateHeaderBytes;
  for (const auto& block : message.mean.blocks()) {
    size += kBlockHeaderBytes + BlockPayloadBytes(block.value);
  }
  return size + kDoubleBytes * TriangleSize(static_cast<std::size_t>(message.covariance.rows()));
}

std::vector<std::uint8_t> Serialize(const RmiMessage& message) {
  ByteWriter out(kRmiBytes);
  out.U8(static_cast<std::uint8_t>(MessageType::kRmi));
  out.I32(message.sender);
  out.F64(message.time);
  const lie::SE2::Element& delta = message.rmi.delta;
  out.F64(Heading(delta.topLeftCorner<2, 2>()));
  out.F64(delta(0, 2));
  out.F64(delta(1, 2));
  out.UpperTriangle(message.rmi.covariance);
  out.F64(message.rmi.start_time);
  out.F64(message.rmi.duration);
  return out.Take();
}

std::vector<std::uint8_t> Serialize(const SharedStateMessage& message) {
  ByteWriter out(SerializedSize(message));  // checks RequireEncodable
  out.U8(static_cast<std::uint8_t>(MessageType::kSharedState));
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
  in.ExpectType(MessageType::kRmi, "RMI");
  RmiMessage message;
  message.sender = in.I32("sender");
  message.time = in.F64("time");
  const Eigen::Vector3d pose = in.Doubles<3>("delta (heading, x, y)");
  message.rmi.delta = lie::SE2::Make(pose(0), pose.tail<2>());
  message.rmi.covariance = in.UpperTriangle(3, "covariance");
  message.rmi.start_time = in.F64("start_time");
  message.rmi.duration = in.F64("duration");
  in.ExpectEnd();
  return message;
}

SharedStateMessage DeserializeSharedState(const std::vector<std::uint8_t>& bytes) {
  ByteReader in(bytes, "DeserializeSharedState");
  in.ExpectType(MessageType::kSharedState, "shared state");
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

MessageProblem Check(const RmiMessage& message, int num_robots) {
  if (!KnownRobot(message.sender, num_robots)) {
    return UnknownRobot("sender_unknown", "sender", message.sender, num_robots);
  }
  const factors::Se2Rmi& rmi = message.rmi;
  if (!std::isfinite(message.time)) return NonFiniteTime("time", message.time);
  if (!std::isfinite(rmi.start_time)) return NonFiniteTime("start_time", rmi.start_time);
  if (!std::isfinite(rmi.duration)) return NonFiniteTime("duration", rmi.duration);
  if (rmi.duration < 0.0) {
    std::ostringstream detail;
    detail << "duration " << rmi.duration << " is negative";
    return Problem("malformed", detail.str());
  }
  if (!rmi.delta.allFinite()) return Problem("non_finite", "delta has non-finite entries");
  if (!rmi.covariance.allFinite()) {
    return Problem("non_finite", "covariance has non-finite entries");
  }
  const std::string group = GroupProblem(BlockValue(GroupValue<lie::SE2>{rmi.delta}));
  if (!group.empty()) return Problem("not_on_group", "delta: " + group);
  const Eigen::MatrixXd p = rmi.covariance;
  const std::string symmetry = SymmetryProblem(p);
  if (!symmetry.empty()) return Problem("not_positive_definite", symmetry);
  const double min_eigenvalue = MinEigenvalue(p);
  const double scale = p.cwiseAbs().maxCoeff();
  if (min_eigenvalue < -kSemiDefiniteTolerance * scale) {
    std::ostringstream detail;
    detail << "covariance is not positive semi-definite: min eigenvalue " << min_eigenvalue;
    return Problem("not_positive_definite", detail.str());
  }
  return {};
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
  const Eigen::MatrixXd& p = message.covariance;
  if (p.rows() != mean.Dim() || p.cols() != mean.Dim()) {
    return Problem("malformed", "covariance is " + std::to_string(p.rows()) + "x" +
                                    std::to_string(p.cols()) + " for a " +
                                    std::to_string(mean.Dim()) + "-dimensional mean");
  }
  for (const auto& block : mean.blocks()) {
    const Eigen::Map<const Eigen::VectorXd> ambient(lie::AmbientData(block.value),
                                                    lie::AmbientSize(block.value));
    if (!ambient.allFinite()) {
      return Problem("non_finite", "mean block " + lie::ToString(block.key) + " (" +
                                       lie::GroupName(block.value) + ") has non-finite entries");
    }
  }
  if (!p.allFinite()) return Problem("non_finite", "covariance has non-finite entries");
  for (const auto& block : mean.blocks()) {
    const std::string group = GroupProblem(block.value);
    if (!group.empty()) {
      return Problem("not_on_group", "mean block " + lie::ToString(block.key) + " (" +
                                         lie::GroupName(block.value) + "): " + group);
    }
  }
  const std::string symmetry = SymmetryProblem(p);
  if (!symmetry.empty()) return Problem("not_positive_definite", symmetry);
  if (Eigen::LLT<Eigen::MatrixXd>(p).info() != Eigen::Success) {
    std::ostringstream detail;
    detail << "covariance is not positive definite: Cholesky failed, min eigenvalue "
           << MinEigenvalue(p);
    return Problem("not_positive_definite", detail.str());
  }
  return {};
}

}  // namespace dclipse::consensus
