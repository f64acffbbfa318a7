#include "row_file.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "mrclam/dataset.hpp"

namespace poleslam::mrclam {

bool RowFile::open(const std::string& path, int values, std::string* error, bool ordered) {
  path_ = path;
  values_ = values;
  ordered_ = ordered;
  line_ = 0;
  in_.open(path);
  if (!in_) {
    *error = path + ": cannot open";
    return false;
  }
  return true;
}

std::string RowFile::where(int64_t line) const {
  return path_ + ":" + std::to_string(line) + ": ";
}

namespace {

/// Splits `s` at blanks and tabs into at most `max` fields. @return the field count, or max+1
/// when there are more.
int split(char* s, char** fields, int max) {
  int n = 0;
  char* p = s;
  for (;;) {
    while (*p == ' ' || *p == '\t' || *p == '\r') *p++ = '\0';
    if (*p == '\0') return n;
    if (n == max) return max + 1;
    fields[n++] = p;
    while (*p != '\0' && *p != ' ' && *p != '\t' && *p != '\r') ++p;
  }
}

/// 1 row, 0 blank or comment, -1 error.
int parse(std::string& text, int values, int64_t line, const std::string& path, Row* row,
          std::string* error) {
  const size_t first = text.find_first_not_of(" \t\r");
  if (first == std::string::npos || text[first] == '#') return 0;
  if (text.find('\0') != std::string::npos) {
    *error = path + ":" + std::to_string(line) + ": NUL byte";
    return -1;
  }
  char* fields[5];
  const int n = split(text.data(), fields, values + 1);
  if (n != values + 1) {
    *error = path + ":" + std::to_string(line) + ": expected " + std::to_string(values + 1) +
             " columns, got " + (n > values + 1 ? "more" : std::to_string(n));
    return -1;
  }
  row->line = line;
  if (!parse_time_us(fields[0], &row->t_us)) {
    *error = path + ":" + std::to_string(line) + ": '" + fields[0] +
             "' is not a non-negative decimal number";
    return -1;
  }
  for (int k = 0; k < values; ++k) {
    char* end = nullptr;
    const double d = std::strtod(fields[k + 1], &end);
    if (end == fields[k + 1] || *end != '\0' || !std::isfinite(d)) {
      *error = path + ":" + std::to_string(line) + ": column " + std::to_string(k + 2) + " '" +
               fields[k + 1] + "' is not a finite number";
      return -1;
    }
    row->v[k] = d;
  }
  return 1;
}

}  // namespace

int RowFile::read_raw(Row* row, std::string* error) {
  std::string text;
  while (std::getline(in_, text)) {
    ++line_;
    const int r = parse(text, values_, line_, path_, row, error);
    if (r > 0) ++rows_read_;
    if (r != 0) return r;
  }
  if (in_.bad()) {
    *error = path_ + ": read error";
    return -1;
  }
  return 0;
}

int RowFile::read(Row* row, std::string* error) {
  if (!ordered_) return read_raw(row, error);
  for (;;) {
    if (!have_cur_) {
      if (have_next_) {
        cur_ = next_;
        have_next_ = false;
      } else {
        if (eof_) return 0;
        const int r = read_raw(&cur_, error);
        if (r < 0) return r;
        if (r == 0) {
          eof_ = true;
          return 0;
        }
      }
      have_cur_ = true;
    }
    if (have_last_ && cur_.t_us < last_.t_us) {
      ++rows_dropped_;
      have_cur_ = false;
      continue;
    }
    if (!have_next_ && !eof_) {
      const int r = read_raw(&next_, error);
      if (r < 0) return r;
      if (r == 0) eof_ = true;
      have_next_ = r > 0;
    }
    if (have_next_ && next_.t_us < cur_.t_us && (!have_last_ || next_.t_us >= last_.t_us)) {
      ++rows_dropped_;  // cur_ is later than both neighbours: a spike
      have_cur_ = false;
      continue;
    }
    *row = cur_;
    last_ = cur_;
    have_last_ = true;
    have_cur_ = false;
    return 1;
  }
}

bool RowFile::first_time(uint64_t* t_us, std::string* error) const {
  RowFile f;
  if (!f.open(path_, values_, error, ordered_)) return false;
  Row row;
  const int r = f.read(&row, error);
  if (r < 0) return false;
  *t_us = r > 0 ? row.t_us : std::numeric_limits<uint64_t>::max();
  return true;
}

}  // namespace poleslam::mrclam
