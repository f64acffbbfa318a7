// Rows of the MRCLAM .dat files: '#' comment lines, then whitespace-separated numbers, the first
// a time in seconds (parsed exactly to microseconds), the others doubles. Internal to the room.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>

namespace poleslam::mrclam {

struct Row {
  int64_t line = 0;   ///< 1-based line in the file
  uint64_t t_us = 0;  ///< first column (seconds in the files) in microseconds
  double v[4] = {0, 0, 0, 0};
};

class RowFile {
 public:
  /// `values`: number of columns after the first (at most 4). `ordered`: read() yields rows in
  /// non-decreasing time (see below). @return false with *error.
  bool open(const std::string& path, int values, std::string* error, bool ordered = false);
  /// 1: a row; 0: end of file; -1: error (*error = "FILE:LINE: what").
  /// Ordered files drop a row older than the last row yielded, and an isolated spike: a row
  /// later than the row after it when that row is not older than the last row yielded (one
  /// corrupt stamp must neither make every later row "out of order" nor open a huge gap). One
  /// extra row of look-ahead.
  int read(Row* row, std::string* error);
  /// Time of the first row read() would yield, without consuming it (max uint64 when none).
  bool first_time(uint64_t* t_us, std::string* error) const;
  /// "FILE:LINE: "
  std::string where(int64_t line) const;
  const std::string& path() const { return path_; }
  int64_t rows_read() const { return rows_read_; }        ///< data rows parsed so far
  int64_t rows_dropped() const { return rows_dropped_; }  ///< of those, dropped as out of order

 private:
  /// The next parsed data row of the file, in file order.
  int read_raw(Row* row, std::string* error);

  std::ifstream in_;
  std::string path_;
  int values_ = 0;
  bool ordered_ = false;
  int64_t line_ = 0;
  int64_t rows_read_ = 0;
  int64_t rows_dropped_ = 0;
  bool have_last_ = false, have_cur_ = false, have_next_ = false, eof_ = false;
  Row last_{}, cur_{}, next_{};
};

}  // namespace poleslam::mrclam
