// can_log/candump.hpp: can-utils `candump -l` log lines, parsed and written.
//
// Line format (can-utils lib.c / candump.c, one frame per line, '\n' terminated):
//
//   (1436509052.249713) can0 123#DEADBEEF          standard id: exactly 3 hex digits
//   (1436509052.249713) can0 12345678#0102         extended id: exactly 8 hex digits
//   (1436509052.249713) can0 123#R                 remote request, DLC 0
//   (1436509052.249713) can0 123#R5                remote request, DLC 5
//   (1436509052.249713) can0 20000040#0000000000000000
//                                                  error frame: 8 digits with CAN_ERR_FLAG
//   data: up to 8 bytes as 2 hex digits each, optionally separated by '.' (cansend style).
//   seconds.micros: candump writes %010lu.%06lu (wall clock); our recorder writes the host
//   monotonic stamp_us the same way, so a log replays on its own time base.
//   An optional trailing " R" or " T" (direction, written by can-utils' asc2log) is accepted.
//   CAN FD (`##`) frames are rejected as kUnsupported (classic CAN only).
//
// Pure functions on strings: no allocation except where a std::vector is passed in, no I/O.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hal/can_bus.hpp"
#include "hal/status.hpp"

namespace poleslam::drivers::can_log {

struct CandumpRecord {
  static constexpr size_t kMaxIfaceLen = 15;  ///< IFNAMSIZ - 1
  hal::CanFrame frame;                        ///< frame.stamp_us = the log stamp in microseconds
  char iface[kMaxIfaceLen + 1] = {};
  char direction = 0;  ///< 'R' / 'T' when the line carried one (asc2log), else 0
};

struct ParseError {
  size_t line = 0;        ///< 1-based line number (parse_candump_text), 0 for a single line
  size_t column = 0;      ///< 1-based column of the offending character
  const char* what = "";  ///< static description
};

/// Parses one line (without or with its trailing '\n' / "\r\n").
/// @return kOk; kMalformed with *err (may be null) telling the column and why; kUnsupported
///         for CAN FD frames.
hal::Status parse_candump_line(std::string_view line, CandumpRecord* out, ParseError* err);

/// Writes one line including '\n' into buf (NUL terminated).
/// @return characters written without the NUL, or 0 when cap is too small (kMaxLineLen + 1 is
///         always enough) or the record is invalid (dlc > 8, empty / too long iface).
constexpr size_t kMaxLineLen = 80;
size_t format_candump_line(const CandumpRecord& rec, char* buf, size_t cap);

/// Parses a whole log. Empty lines are skipped; the first bad line stops parsing with *err
/// naming its line number. Records parsed before the error stay in *out.
hal::Status parse_candump_text(std::string_view text, std::vector<CandumpRecord>* out,
                               ParseError* err);

/// Convenience: one formatted line as a std::string (tools, tests).
std::string to_candump_line(const hal::CanFrame& frame, std::string_view iface);

/// "line 12, column 7: bad hex digit in data" (for CLI messages).
std::string describe(const ParseError& err);

}  // namespace poleslam::drivers::can_log
