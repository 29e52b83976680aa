// The wire's encoding primitives (consensus/messages.h has the format):
// little-endian integers, IEEE-754 doubles by their bits, symmetric
// matrices by their upper triangle, strings by their length and bytes,
// written into a buffer reserved to the message's size and read back with
// every read checked against the input's end. They know nothing of
// messages; the codecs in messages.cc do (and experiments/trial_result.cc,
// a Monte Carlo trial's result between the processes of an MPI job).
#ifndef DCLIPSE_CONSENSUS_WIRE_H_
#define DCLIPSE_CONSENSUS_WIRE_H_

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace dclipse::consensus::wire {

constexpr std::size_t kDoubleBytes = 8;

inline std::size_t TriangleSize(std::size_t n) { return n * (n + 1) / 2; }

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
  void I64(std::int64_t value) {
    std::uint64_t bits;
    std::memcpy(&bits, &value, sizeof(bits));
    Unsigned(bits, 8);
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
  // Its length (U32), then its bytes.
  void String(const std::string& text) {
    U32(static_cast<std::uint32_t>(text.size()));
    bytes_.insert(bytes_.end(), text.begin(), text.end());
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
  std::int64_t I64(const char* field) {
    const std::uint64_t bits = Unsigned(8, field);
    std::int64_t value;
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
  // n doubles; checks the input holds them before allocating.
  Eigen::VectorXd Doubles(std::uint32_t n, const char* field) {
    Need(n * std::uint64_t{kDoubleBytes}, field);
    Eigen::VectorXd values(n);
    for (Eigen::Index i = 0; i < values.size(); ++i) values(i) = F64(field);
    return values;
  }
  // A string written by ByteWriter::String.
  std::string String(const char* field) {
    const std::uint32_t size = U32(field);
    Need(size, field);
    std::string text(bytes_.begin() + static_cast<std::ptrdiff_t>(position_),
                     bytes_.begin() + static_cast<std::ptrdiff_t>(position_ + size));
    position_ += size;
    return text;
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

}  // namespace dclipse::consensus::wire

#endif  // DCLIPSE_CONSENSUS_WIRE_H_
