// Comma-separated files with a header line, as the data sets store them
// (datasets/miluv.h), and the errors that name where a file is wrong.
//
// Reading. The first line names the columns; CsvReader finds a column by its
// name, so columns may come in any order and extra ones are ignored. A line
// is split at the commas outside double quotes; the quotes are removed and
// "" inside a quoted field is one quote character (a quoted field cannot
// span lines). A '\r' before the line end is removed and blank lines are
// skipped. Every row has as many fields as the header.
//
// Numbers are decimal (std::from_chars syntax: no leading '+'), surrounding
// blanks allowed; the reader's typed accessors accept only finite values. A
// list field is a bracketed list of numbers separated by commas ("[1, 2, 3]")
// or by blanks ("[1 2 3]", "[ 1  2 3 ]").
//
// Writing. CsvWriter writes a header and rows of fields, quoting a field that
// holds a comma, a quote or a line break; FormatDouble gives the shortest text
// that reads back to the same double, so a written file reads back exactly.
//
// Errors: every problem of a file throws DataFileError naming the file (its
// path as given), the line (1 = the header; 0 when the problem is not on one
// line, e.g. a missing file) and the column's name ("" if none).
#ifndef DCLIPSE_DATASETS_CSV_H_
#define DCLIPSE_DATASETS_CSV_H_

#include <cstddef>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace dclipse::datasets {

// what() reads `<file>:<line>: column "<column>": <problem>`, without the
// line if it is 0 and without the column part if the column is "".
class DataFileError : public std::runtime_error {
 public:
  DataFileError(std::string file, long line, std::string column, const std::string& problem);
  const std::string& file() const { return file_; }
  long line() const { return line_; }
  const std::string& column() const { return column_; }

 private:
  std::string file_;
  long line_;
  std::string column_;
};

// Where a field is, for the errors of the parsers below.
struct FieldLocation {
  std::string file;
  long line = 0;
  std::string column;
};

// The number the whole text spells (blanks around it allowed). Throws
// DataFileError at `where`: "malformed number" (not a number, or out of
// double's range) or "non-finite value" (nan, inf).
double ParseFinite(std::string_view text, const FieldLocation& where);
// The integer the whole text spells (blanks around it allowed); throws
// DataFileError at `where` otherwise.
long ParseInteger(std::string_view text, const FieldLocation& where);
// A bracketed list of exactly `count` finite numbers; throws DataFileError
// at `where` otherwise.
std::vector<double> ParseFiniteList(std::string_view text, size_t count,
                                    const FieldLocation& where);
// The shortest text that ParseFinite reads back as `value` exactly.
std::string FormatDouble(double value);

class CsvReader {
 public:
  // Opens the file and reads its header. Throws DataFileError: a missing or
  // unreadable file (line 0), an empty file or a header naming a column twice
  // (line 1).
  explicit CsvReader(std::string path);

  const std::string& path() const { return path_; }
  const std::vector<std::string>& header() const { return header_; }
  bool HasColumn(const std::string& name) const { return columns_.count(name) > 0; }
  // The column's index; throws DataFileError(path, 1, name, ...) if the header
  // does not have it.
  int Column(const std::string& name) const;

  // Moves to the next row; false at the end of the file. Throws
  // DataFileError for a row with another number of fields than the header or
  // an unterminated quote.
  bool ReadRow();
  // The current row's line number (1 = the header).
  long line() const { return line_; }

  // The current row's fields (the column's index from Column), parsed as
  // ParseFinite, ParseInteger and ParseFiniteList do at Where(column).
  const std::string& Text(int column) const { return fields_.at(static_cast<size_t>(column)); }
  double Number(int column) const { return ParseFinite(Text(column), Where(column)); }
  long Integer(int column) const { return ParseInteger(Text(column), Where(column)); }
  std::vector<double> Numbers(int column, size_t count) const {
    return ParseFiniteList(Text(column), count, Where(column));
  }
  // The current row's field of the column.
  FieldLocation Where(int column) const;

  // Throws DataFileError(path, line, the column's name, problem) for the
  // current row.
  [[noreturn]] void Fail(int column, const std::string& problem) const;

 private:
  std::string path_;
  std::ifstream in_;
  std::vector<std::string> header_;
  std::map<std::string, int> columns_;
  std::vector<std::string> fields_;
  long line_ = 0;
};

class CsvWriter {
 public:
  // Creates (or replaces) the file and writes the header; throws
  // DataFileError(path, 0, "", ...) if the file cannot be opened.
  CsvWriter(std::string path, const std::vector<std::string>& header);

  // Writes one row; throws std::invalid_argument if it has another number of
  // fields than the header.
  void WriteRow(const std::vector<std::string>& fields);
  // Flushes and closes the file; throws DataFileError(path, 0, "", ...) if
  // any write failed. (The destructor closes without checking.)
  void Close();

 private:
  std::string path_;
  std::ofstream out_;
  size_t num_columns_;
};

}  // namespace dclipse::datasets

#endif  // DCLIPSE_DATASETS_CSV_H_
