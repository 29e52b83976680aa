#include "datasets/csv.h"

#include <charconv>
#include <cmath>
#include <optional>
#include <system_error>
#include <utility>

namespace dclipse::datasets {
namespace {

std::string Location(const std::string& file, long line, const std::string& column) {
  std::string where = file;
  if (line > 0) where += ":" + std::to_string(line);
  if (!column.empty()) where += ": column \"" + column + "\"";
  return where;
}

std::string_view Trim(std::string_view text) {
  const size_t begin = text.find_first_not_of(" \t");
  if (begin == std::string_view::npos) return {};
  const size_t end = text.find_last_not_of(" \t");
  return text.substr(begin, end - begin + 1);
}

// Whether the whole text (blanks around it allowed) spells a T, the value
// then in *value.
template <class T>
bool WholeNumber(std::string_view text, T* value) {
  const std::string_view number = Trim(text);
  const auto [end, error] = std::from_chars(number.data(), number.data() + number.size(), *value);
  return !number.empty() && error == std::errc() && end == number.data() + number.size();
}

// The numbers' texts of a bracketed list, "[1, 2, 3]" or "[ 1  2 3]"; none
// if the text is not bracketed, one empty token per missing number between
// commas (ParseFinite rejects it).
std::vector<std::string_view> ListTokens(std::string_view text) {
  text = Trim(text);
  if (text.size() < 2 || text.front() != '[' || text.back() != ']') return {};
  const std::string_view inside = text.substr(1, text.size() - 2);
  const bool by_commas = inside.find(',') != std::string_view::npos;
  std::vector<std::string_view> tokens;
  size_t begin = 0;
  while (begin <= inside.size()) {
    size_t end = by_commas ? inside.find(',', begin) : inside.find_first_of(" \t", begin);
    if (end == std::string_view::npos) end = inside.size();
    const std::string_view token = inside.substr(begin, end - begin);
    // A run of blanks is one separator; between two commas a number stands.
    if (by_commas || !token.empty()) tokens.push_back(token);
    begin = end + 1;
  }
  return tokens;
}

// The fields of one line; nullopt if a quote is not closed.
std::optional<std::vector<std::string>> SplitLine(std::string_view line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == '"' && quoted && i + 1 < line.size() && line[i + 1] == '"') {
      fields.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  if (quoted) return std::nullopt;
  return fields;
}

// Reads the next line that is not blank, counting lines; false at the end.
bool NextLine(std::ifstream& in, long* line_number, std::string* line) {
  while (std::getline(in, *line)) {
    ++*line_number;
    if (!line->empty() && line->back() == '\r') line->pop_back();
    if (!Trim(*line).empty()) return true;
  }
  return false;
}

std::string QuotedIfNeeded(const std::string& field) {
  if (field.find_first_of(",\"\r\n") == std::string::npos) return field;
  std::string quoted = "\"";
  for (char c : field) {
    quoted += c;
    if (c == '"') quoted += '"';
  }
  return quoted + "\"";
}

}  // namespace

DataFileError::DataFileError(std::string file, long line, std::string column,
                             const std::string& problem)
    : std::runtime_error(Location(file, line, column) + ": " + problem),
      file_(std::move(file)),
      line_(line),
      column_(std::move(column)) {}

double ParseFinite(std::string_view text, const FieldLocation& where) {
  double value = 0.0;
  if (!WholeNumber(text, &value)) {
    throw DataFileError(where.file, where.line, where.column,
                        "malformed number \"" + std::string(text) + "\"");
  }
  if (!std::isfinite(value)) {
    throw DataFileError(where.file, where.line, where.column,
                        "non-finite value \"" + std::string(text) + "\"");
  }
  return value;
}

long ParseInteger(std::string_view text, const FieldLocation& where) {
  long value = 0;
  if (!WholeNumber(text, &value)) {
    throw DataFileError(where.file, where.line, where.column,
                        "malformed integer \"" + std::string(text) + "\"");
  }
  return value;
}

std::vector<double> ParseFiniteList(std::string_view text, size_t count,
                                    const FieldLocation& where) {
  const std::vector<std::string_view> tokens = ListTokens(text);
  if (tokens.size() != count) {
    throw DataFileError(where.file, where.line, where.column,
                        "not a bracketed list of " + std::to_string(count) + " numbers: \"" +
                            std::string(text) + "\"");
  }
  std::vector<double> values;
  for (std::string_view token : tokens) values.push_back(ParseFinite(token, where));
  return values;
}

std::string FormatDouble(double value) {
  char buffer[64];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  (void)error;  // 64 characters hold any double
  return std::string(buffer, end);
}

CsvReader::CsvReader(std::string path) : path_(std::move(path)), in_(path_) {
  if (!in_) throw DataFileError(path_, 0, "", "missing file (or not readable)");
  std::string line;
  if (!NextLine(in_, &line_, &line)) throw DataFileError(path_, 1, "", "no header line");
  if (line_ != 1) throw DataFileError(path_, 1, "", "the header is not the first line");
  std::optional<std::vector<std::string>> header = SplitLine(line);
  if (!header) throw DataFileError(path_, 1, "", "unterminated quote");
  header_ = std::move(*header);
  for (size_t i = 0; i < header_.size(); ++i) {
    if (!columns_.emplace(header_[i], static_cast<int>(i)).second) {
      throw DataFileError(path_, 1, header_[i], "the header names this column twice");
    }
  }
}

int CsvReader::Column(const std::string& name) const {
  const auto it = columns_.find(name);
  if (it == columns_.end()) throw DataFileError(path_, 1, name, "missing column");
  return it->second;
}

bool CsvReader::ReadRow() {
  std::string line;
  if (!NextLine(in_, &line_, &line)) return false;
  std::optional<std::vector<std::string>> fields = SplitLine(line);
  if (!fields) throw DataFileError(path_, line_, "", "unterminated quote");
  if (fields->size() != header_.size()) {
    throw DataFileError(path_, line_, "",
                        std::to_string(fields->size()) + " fields, the header has " +
                            std::to_string(header_.size()));
  }
  fields_ = std::move(*fields);
  return true;
}

FieldLocation CsvReader::Where(int column) const {
  return {path_, line_, header_.at(static_cast<size_t>(column))};
}

void CsvReader::Fail(int column, const std::string& problem) const {
  const FieldLocation where = Where(column);
  throw DataFileError(where.file, where.line, where.column, problem);
}

CsvWriter::CsvWriter(std::string path, const std::vector<std::string>& header)
    : path_(std::move(path)), out_(path_, std::ios::trunc), num_columns_(header.size()) {
  if (!out_) throw DataFileError(path_, 0, "", "cannot create the file");
  WriteRow(header);
}

void CsvWriter::WriteRow(const std::vector<std::string>& fields) {
  if (fields.size() != num_columns_) {
    throw std::invalid_argument("CsvWriter " + path_ + ": a row of " +
                                std::to_string(fields.size()) + " fields, the header has " +
                                std::to_string(num_columns_));
  }
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) out_ << ',';
    out_ << QuotedIfNeeded(fields[i]);
  }
  out_ << '\n';
}

void CsvWriter::Close() {
  out_.close();
  if (out_.fail()) throw DataFileError(path_, 0, "", "writing failed");
}

}  // namespace dclipse::datasets
