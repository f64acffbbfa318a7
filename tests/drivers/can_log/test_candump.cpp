// candump -l line parser / writer: every field form can-utils writes, and the error paths.
#include <doctest/doctest.h>

#include <cstring>
#include <string>
#include <vector>

#include "can_log/candump.hpp"

using poleslam::hal::CanFrame;
using poleslam::hal::Status;
namespace cl = poleslam::drivers::can_log;

TEST_CASE("standard, extended, RTR and error frames parse as can-utils defines them") {
  cl::CandumpRecord r;
  cl::ParseError e;
  REQUIRE(cl::parse_candump_line("(1436509052.249713) vcan0 044#2A366C2BBA", &r, &e) ==
          Status::kOk);
  CHECK(r.frame.stamp_us == 1436509052249713ull);
  CHECK(std::string(r.iface) == "vcan0");
  CHECK(r.frame.id == 0x044);
  CHECK(r.frame.dlc == 5);
  CHECK(r.frame.data[0] == 0x2A);
  CHECK(r.frame.data[4] == 0xBA);
  CHECK(r.direction == 0);

  REQUIRE(cl::parse_candump_line("(0000000001.000002) can1 1F334455#1122", &r, &e) == Status::kOk);
  CHECK(r.frame.id == (0x1F334455u | CanFrame::kExtendedFlag));
  CHECK(r.frame.raw_id() == 0x1F334455u);
  CHECK(r.frame.dlc == 2);
  CHECK(r.frame.stamp_us == 1000002u);

  REQUIRE(cl::parse_candump_line("(1.000000) can0 123#R", &r, &e) == Status::kOk);
  CHECK(r.frame.id == (0x123u | CanFrame::kRtrFlag));
  CHECK(r.frame.dlc == 0);
  REQUIRE(cl::parse_candump_line("(1.000000) can0 00000123#r5", &r, &e) == Status::kOk);
  CHECK(r.frame.id == (0x123u | CanFrame::kRtrFlag | CanFrame::kExtendedFlag));
  CHECK(r.frame.dlc == 5);

  REQUIRE(cl::parse_candump_line("(1.000000) can0 20000040#0000000000000000", &r, &e) ==
          Status::kOk);
  CHECK(r.frame.is_error());
  CHECK(r.frame.raw_id() == 0x40u);
  CHECK(r.frame.dlc == 8);

  REQUIRE(cl::parse_candump_line("(1.000000) can0 181#", &r, &e) == Status::kOk);  // DLC 0
  CHECK(r.frame.dlc == 0);
  REQUIRE(cl::parse_candump_line("(1.000000) can0 181#de.ad.be.ef\r\n", &r, &e) == Status::kOk);
  CHECK(r.frame.dlc == 4);
  CHECK(r.frame.data[3] == 0xEF);
  REQUIRE(cl::parse_candump_line("(1.000000) can0 181#0102 R", &r, &e) == Status::kOk);
  CHECK(r.direction == 'R');
  REQUIRE(cl::parse_candump_line("(1.000000) can0 123#R T", &r, &e) == Status::kOk);
  CHECK(r.direction == 'T');
  CHECK((r.frame.id & CanFrame::kRtrFlag) != 0);
}

TEST_CASE("bad lines give the column and a reason") {
  struct Bad {
    const char* line;
    size_t column;
  };
  const Bad bad[] = {
      {"1436509052.249713) can0 044#00", 1},              // no '('
      {"(1436509052.24971) can0 044#00", 18},             // 5 fractional digits
      {"(1436509052.2497130) can0 044#00", 19},           // 7 fractional digits
      {"(1436509052) can0 044#00", 12},                   // no '.'
      {"(1.000000)can0 044#00", 11},                      // no space
      {"(1.000000) can0", 16},                            // no frame
      {"(1.000000) can0 04#00", 17},                      // 2-digit id
      {"(1.000000) can0 0444#00", 17},                    // 4-digit id
      {"(1.000000) can0 800#00", 17},                     // standard id > 0x7FF
      {"(1.000000) can0 3FFFFFFFF#00", 25},               // 9 digits
      {"(1.000000) can0 044#0", 22},                      // odd digits
      {"(1.000000) can0 044#0G", 22},                     // bad hex
      {"(1.000000) can0 044#000102030405060708", 37},     // 9 bytes
      {"(1.000000) can0 044#00 X", 23},                   // trailing junk
      {"(1.000000) can0 044#R9", 22},                     // RTR length > 8
      {"(1.000000) averyveryverylongifname 044#00", 12},  // iface > 15
      {"(1.000000) can0 0x44#00", 18},
      {"", 1},
  };
  for (const Bad& b : bad) {
    CAPTURE(b.line);
    cl::CandumpRecord r;
    cl::ParseError e;
    CHECK(cl::parse_candump_line(b.line, &r, &e) == Status::kMalformed);
    CHECK(e.column == b.column);
    CHECK(std::strlen(e.what) > 0);
  }
  cl::CandumpRecord r;
  CHECK(cl::parse_candump_line("(1.000000) can0 123##1112233", &r, nullptr) ==
        Status::kUnsupported);
  CHECK(cl::parse_candump_line("(1.000000) can0 123#00", nullptr, nullptr) ==
        Status::kInvalidArgument);
}

TEST_CASE("format writes candump -l lines that parse back to the same frame") {
  std::vector<CanFrame> frames;
  CanFrame f;
  f.id = 0x181;
  f.dlc = 8;
  for (int i = 0; i < 8; ++i) f.data[i] = static_cast<uint8_t>(0xF0 + i);
  f.stamp_us = 1700000000123456ull;
  frames.push_back(f);
  f = CanFrame{};
  f.id = 0x080;
  f.stamp_us = 5;  // small stamps are zero-padded like candump's %010lu
  frames.push_back(f);
  f = CanFrame{};
  f.id = 0x12345678u | CanFrame::kExtendedFlag;
  f.dlc = 1;
  f.data[0] = 0xAB;
  frames.push_back(f);
  f = CanFrame{};
  f.id = 0x7FFu | CanFrame::kRtrFlag;
  f.dlc = 3;
  frames.push_back(f);
  f = CanFrame{};
  f.id = CanFrame::kErrorFlag | 0x104u;
  f.dlc = 8;
  f.data[1] = 0x10;
  frames.push_back(f);
  CHECK(cl::to_candump_line(frames[0], "can0") ==
        "(1700000000.123456) can0 181#F0F1F2F3F4F5F6F7\n");
  CHECK(cl::to_candump_line(frames[1], "can0") == "(0000000000.000005) can0 080#\n");
  CHECK(cl::to_candump_line(frames[2], "can0") == "(0000000000.000000) can0 12345678#AB\n");
  CHECK(cl::to_candump_line(frames[3], "can0") == "(0000000000.000000) can0 7FF#R3\n");
  CHECK(cl::to_candump_line(frames[4], "can0") ==
        "(0000000000.000000) can0 20000104#0010000000000000\n");
  for (const CanFrame& in : frames) {
    cl::CandumpRecord r;
    REQUIRE(cl::parse_candump_line(cl::to_candump_line(in, "vcan3"), &r, nullptr) == Status::kOk);
    CHECK(r.frame.id == in.id);
    CHECK(r.frame.dlc == in.dlc);
    CHECK(r.frame.stamp_us == in.stamp_us);
    if ((in.id & CanFrame::kRtrFlag) == 0) CHECK(std::memcmp(r.frame.data, in.data, in.dlc) == 0);
    CHECK(std::string(r.iface) == "vcan3");
  }
  // Invalid records and short buffers write nothing.
  cl::CandumpRecord rec;
  rec.frame = frames[0];
  char buf[cl::kMaxLineLen + 1];
  CHECK(cl::format_candump_line(rec, buf, sizeof(buf)) == 0);  // empty iface
  std::memcpy(rec.iface, "can0", 4);
  CHECK(cl::format_candump_line(rec, buf, 10) == 0);
  CHECK(cl::format_candump_line(rec, buf, sizeof(buf)) > 0);
  rec.frame.dlc = 9;
  CHECK(cl::format_candump_line(rec, buf, sizeof(buf)) == 0);
  rec.frame.dlc = 1;
  rec.frame.id = 0x800;  // standard id out of range
  CHECK(cl::format_candump_line(rec, buf, sizeof(buf)) == 0);
}

TEST_CASE("parse_candump_text reports the failing line number and keeps earlier records") {
  const std::string text =
      "(1.000000) can0 080#01\n"
      "\n"
      "(1.000200) can0 181#00010000\r\n"
      "(1.000400) can0 182#0001000\n"
      "(1.000600) can0 080#02\n";
  std::vector<cl::CandumpRecord> recs;
  cl::ParseError e;
  CHECK(cl::parse_candump_text(text, &recs, &e) == Status::kMalformed);
  CHECK(e.line == 4);
  CHECK(e.column == 28);  // where the missing digit should be
  CHECK(recs.size() == 2);
  CHECK(cl::describe(e).find("line 4, column 28") == 0);
  recs.clear();
  CHECK(cl::parse_candump_text("(1.000000) can0 080#01\n(2.000000) can0 080#02", &recs, &e) ==
        Status::kOk);
  CHECK(recs.size() == 2);  // last line without '\n'
  recs.clear();
  CHECK(cl::parse_candump_text("(1.000000) can0 080#01\n(1.0) can0 123##1\n", &recs, &e) ==
        Status::kMalformed);
  CHECK(e.line == 2);
  CHECK(cl::parse_candump_text("(1.000000) can0 123##1\n", &recs, &e) == Status::kUnsupported);
  CHECK(e.line == 1);
}
