// Text files of records, one a line, as the robot streams and the
// evaluation times beside them (experiments/robot_stream.h) and a robot's
// estimates (experiments/robot_process.h) are written: the record's tag,
// then its fields, separated by blanks. TextRecord reads one line's fields in
// order and TextRecordSource a file's records; every problem is a
// datasets::DataFileError naming the file, the line and the field.
#ifndef DCLIPSE_EXPERIMENTS_TEXT_RECORDS_H_
#define DCLIPSE_EXPERIMENTS_TEXT_RECORDS_H_

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "datasets/csv.h"
#include "lie/composite.h"

namespace dclipse::experiments {

// One line's fields, read in order; every problem a DataFileError at the
// file, the line and the field.
class TextRecord {
 public:
  TextRecord(const std::string& file, long line, std::string_view text, int num_robots)
      : file_(&file), line_(line), num_robots_(num_robots) {
    size_t begin = text.find_first_not_of(" \t");
    while (begin != std::string_view::npos) {
      const size_t end = std::min(text.find_first_of(" \t", begin), text.size());
      tokens_.emplace_back(text.substr(begin, end - begin));
      begin = text.find_first_not_of(" \t", end);
    }
    if (tokens_.empty()) Fail("", "empty line");
  }

  const std::string& tag() const { return tokens_[0]; }

  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw datasets::DataFileError(*file_, line_, field, problem);
  }

  std::string_view Next(const std::string& field) {
    if (next_ >= tokens_.size()) Truncated(field);
    return tokens_[next_++];
  }
  double Finite(const std::string& field) {
    const std::string_view text = Next(field);
    if (const std::optional<double> value = FastFinite(text)) return *value;
    return datasets::ParseFinite(text, {*file_, line_, field});  // its error
  }
  // Entry i of a vector field, named "field[i]".
  double Entry(const std::string& field, long i) {
    if (next_ >= tokens_.size()) Truncated(Indexed(field, i));
    const std::string_view text = tokens_[next_++];
    if (const std::optional<double> value = FastFinite(text)) return *value;
    return datasets::ParseFinite(text, {*file_, line_, Indexed(field, i)});  // its error
  }
  double Positive(const std::string& field) {
    const double value = Finite(field);
    if (!(value > 0.0)) Fail(field, "must be > 0, is " + datasets::FormatDouble(value));
    return value;
  }
  double NonNegative(const std::string& field) {
    const double value = Finite(field);
    if (!(value >= 0.0)) Fail(field, "must be >= 0, is " + datasets::FormatDouble(value));
    return value;
  }
  long Integer(const std::string& field, long min = std::numeric_limits<long>::min(),
               long max = std::numeric_limits<long>::max()) {
    const long value = ParsedInteger(field);
    if (value < min || value > max) {
      Fail(field, std::to_string(value) + " is outside [" + std::to_string(min) + ", " +
                      std::to_string(max) + "]");
    }
    return value;
  }
  std::uint64_t Unsigned(const std::string& field) {
    const std::string_view text = Next(field);
    const std::optional<std::uint64_t> value = Fast<std::uint64_t>(text);
    if (!value) Fail(field, "malformed unsigned integer \"" + std::string(text) + "\"");
    return *value;
  }
  // A robot id of the team, 1..N.
  int Robot(const std::string& field) {
    const long robot = ParsedInteger(field);
    if (robot < 1 || robot > num_robots_) {
      Fail(field, "unknown robot id " + std::to_string(robot) + " (the team is robots 1.." +
                      std::to_string(num_robots_) + ")");
    }
    return static_cast<int>(robot);
  }
  lie::BlockKey Key(const std::string& field) {
    lie::BlockKey key;
    key.robot = Robot(field + ".robot");
    key.part = static_cast<int>(Integer(field + ".part", 0, std::numeric_limits<int>::max()));
    key.step = static_cast<int>(Integer(field + ".step", 0, std::numeric_limits<int>::max()));
    return key;
  }
  template <int N>
  Eigen::Matrix<double, N, 1> Vector(const std::string& field) {
    Eigen::Matrix<double, N, 1> values;
    for (int i = 0; i < N; ++i) values(i) = Entry(field, i);
    return values;
  }
  Eigen::VectorXd Vector(const std::string& field, long size) {
    const long remaining = static_cast<long>(tokens_.size() - next_);
    if (size > remaining) Truncated(Indexed(field, remaining));
    Eigen::VectorXd values(size);
    for (long i = 0; i < size; ++i) values(i) = Entry(field, i);
    return values;
  }
  // Throws unless every field was read.
  void Done() const {
    if (next_ < tokens_.size()) {
      Fail("", "\"" + tag() + "\" record with extra fields from field " + std::to_string(next_) +
                   ", \"" + tokens_[next_] + "\"");
    }
  }

 private:
  static std::string Indexed(const std::string& field, long i) {
    return field + "[" + std::to_string(i) + "]";
  }
  // The number a whole token spells, parsed without building an error's
  // location (the common case); nullopt for anything else, which
  // datasets::ParseFinite or ParseInteger then reads or rejects with its error.
  template <class T>
  static std::optional<T> Fast(std::string_view text) {
    T value{};
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size()) return std::nullopt;
    return value;
  }
  static std::optional<double> FastFinite(std::string_view text) {
    const std::optional<double> value = Fast<double>(text);
    return value && std::isfinite(*value) ? value : std::nullopt;
  }
  long ParsedInteger(const std::string& field) {
    const std::string_view text = Next(field);
    if (const std::optional<long> value = Fast<long>(text)) return *value;
    return datasets::ParseInteger(text, {*file_, line_, field});  // its error
  }
  [[noreturn]] void Truncated(const std::string& field) const {
    Fail(field, "truncated record: \"" + tag() + "\" ends after " +
                    std::to_string(tokens_.size() - 1) + " fields, before this one");
  }

  const std::string* file_;
  long line_;
  int num_robots_;
  std::vector<std::string> tokens_;
  size_t next_ = 1;  // after the tag
};

// The file's records in order, with one record of look-ahead.
class TextRecordSource {
 public:
  explicit TextRecordSource(std::string path) : path_(std::move(path)), in_(path_) {
    if (!in_) throw datasets::DataFileError(path_, 0, "", "missing file (or not readable)");
  }

  const std::string& path() const { return path_; }
  long line() const { return line_; }
  void set_num_robots(int num_robots) { num_robots_ = num_robots; }

  // The first line, which must be the format's name and version `magic`
  // (else: "not <what>: the first line must be <magic>").
  void ExpectMagic(const std::string& magic, const std::string& what) {
    std::string text;
    if (!std::getline(in_, text) || text != magic) {
      throw datasets::DataFileError(path_, 1, "",
                                    "not " + what + ": the first line must be " + magic);
    }
    line_ = 1;
  }
  // The next record; nullopt at the end of the file.
  std::optional<TextRecord> Next() {
    if (peeked_) return std::exchange(peeked_, std::nullopt);
    std::string text;
    if (!std::getline(in_, text)) return std::nullopt;
    return TextRecord(path_, ++line_, text, num_robots_);
  }
  // The next record, which must be a `tag` record.
  TextRecord Expect(const std::string& tag) {
    std::optional<TextRecord> record = Next();
    if (!record) {
      throw datasets::DataFileError(
          path_, line_, "", "truncated: the file ends where a \"" + tag + "\" record was expected");
    }
    if (record->tag() != tag) {
      record->Fail("", "expected a \"" + tag + "\" record, found \"" + record->tag() + "\"");
    }
    return std::move(*record);
  }
  // The next record if it is a `tag` record (else it stays next).
  std::optional<TextRecord> NextIf(const std::string& tag) {
    std::optional<TextRecord> record = Next();
    if (record && record->tag() == tag) return record;
    peeked_ = std::move(record);
    return std::nullopt;
  }

 private:
  std::string path_;
  std::ifstream in_;
  long line_ = 0;
  int num_robots_ = 0;
  std::optional<TextRecord> peeked_;
};

// The group a field names; fails naming the field otherwise.
inline lie::GroupKind ReadGroup(TextRecord& in, const std::string& field) {
  const std::string_view name = in.Next(field);
  std::string known;
  for (int k = 0; k <= static_cast<int>(lie::GroupKind::kEuclidean); ++k) {
    const auto kind = static_cast<lie::GroupKind>(k);
    if (name == lie::GroupName(kind)) return kind;
    known += std::string(k == 0 ? "" : ", ") + lie::GroupName(kind);
  }
  in.Fail(field, "unknown group \"" + std::string(name) + "\" (known: " + known + ")");
}

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_TEXT_RECORDS_H_
