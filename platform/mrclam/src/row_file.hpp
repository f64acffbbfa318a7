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
  /// `values`: number of columns after the first (at most 4). @return false with *error.
  bool open(const std::string& path, int values, std::string* error);
  /// 1: a row; 0: end of file; -1: error (*error = "FILE:LINE: what").
  int read(Row* row, std::string* error);
  /// Time of the first data row without consuming it (max uint64 when there is none).
  bool first_time(uint64_t* t_us, std::string* error) const;
  /// "FILE:LINE: "
  std::string where(int64_t line) const;
  const std::string& path() const { return path_; }

 private:
  std::ifstream in_;
  std::string path_;
  int values_ = 0;
  int64_t line_ = 0;
};

}  // namespace poleslam::mrclam
