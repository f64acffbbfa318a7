// `poleslam scan-dump FILE`: decodes a raw SICK byte stream (one direction of a TCP session or
// a serial capture) and prints every scan; with --json one JSON object per scan and a summary
// object as the last line.
#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.hpp"
#include "report.hpp"
#include "sick_lidar/cola.hpp"
#include "sick_lidar/counters.hpp"
#include "sick_lidar/lms2xx.hpp"

namespace poleslam::cli {
namespace {

namespace sick = drivers::sick;

enum class Proto { kLms2xx, kColaA, kColaB };

const char* proto_name(Proto p) {
  switch (p) {
    case Proto::kLms2xx:
      return "lms2xx";
    case Proto::kColaA:
      return "cola-a";
    case Proto::kColaB:
      return "cola-b";
  }
  return "?";
}

struct DumpResult {
  uint64_t scans = 0;
  uint64_t telegrams = 0;
  uint64_t rejected = 0;
  uint64_t undecodable = 0;
  uint64_t bytes_discarded = 0;
  uint64_t dropped = 0;
};

/// Runs one protocol over the whole file; `emit` (may be null) gets every decoded scan.
template <typename Emit>
DumpResult dump(Proto proto, const std::vector<uint8_t>& bytes, uint16_t rssi_threshold,
                sick::Lms2xxUpperBits lms_bits, Emit emit) {
  DumpResult r;
  auto frame = std::make_unique<hal::ScanFrame>();
  auto meta = std::make_unique<sick::LmdScanData>();
  sick::ScanGapDetector gaps(16);
  sick::ColaDecodeOptions copt;
  copt.rssi_reflective_threshold = rssi_threshold;
  sick::Lms2xxDecodeOptions lopt;
  lopt.upper_bits = lms_bits;
  auto on_scan = [&](bool ok, bool has_counters) {
    if (!ok) {
      ++r.undecodable;
      return;
    }
    frame->dropped_before = has_counters ? gaps.update(frame->scan_counter) : 0;
    r.dropped += frame->dropped_before;
    ++r.scans;
    emit(*frame, has_counters);
  };
  const uint8_t* p = bytes.data();
  size_t len = bytes.size();
  if (proto == Proto::kLms2xx) {
    auto f = std::make_unique<sick::Lms2xxFramer>(true);
    for (;;) {
      const sick::FrameEvent ev = f->feed(&p, &len);
      if (ev == sick::FrameEvent::kNeedMore) break;
      if (ev != sick::FrameEvent::kTelegram) continue;
      ++r.telegrams;
      sick::Lms2xxTelegram t;
      if (sick::parse_lms2xx(f->telegram(), true, &t) != hal::Status::kOk ||
          t.command != sick::kLmsReplyValues)
        continue;
      *frame = hal::ScanFrame{};
      frame->scan_counter = static_cast<uint32_t>(r.scans + 1);
      on_scan(sick::decode_lms2xx_scan(t.data, t.data_len, lopt, frame.get()) == hal::Status::kOk,
              false);
    }
    r.rejected = f->stats().rejected;
    r.bytes_discarded = f->stats().bytes_discarded;
    return r;
  }
  auto run_cola = [&](auto& f, sick::ColaVariant v) {
    for (;;) {
      const sick::FrameEvent ev = f.feed(&p, &len);
      if (ev == sick::FrameEvent::kNeedMore) break;
      if (ev != sick::FrameEvent::kTelegram) continue;
      ++r.telegrams;
      const sick::TelegramView t = f.telegram();
      sick::ColaMessage m;
      if (sick::parse_cola_message(t.data, t.size, &m) != hal::Status::kOk ||
          std::strcmp(m.name, "LMDscandata") != 0 ||
          (std::strcmp(m.type, "sSN") != 0 && std::strcmp(m.type, "sRA") != 0))
        continue;  // other replies / commands in the capture
      *frame = hal::ScanFrame{};
      on_scan(sick::decode_lmdscandata(v, t.data, t.size, copt, meta.get(), frame.get()) ==
                  hal::Status::kOk,
              true);
    }
    r.rejected = f.stats().rejected;
    r.bytes_discarded = f.stats().bytes_discarded;
  };
  if (proto == Proto::kColaB) {
    auto f = std::make_unique<sick::ColaBFramer>();
    run_cola(*f, sick::ColaVariant::kB);
  } else {
    auto f = std::make_unique<sick::ColaAFramer>();
    run_cola(*f, sick::ColaVariant::kA);
  }
  return r;
}

bool read_all(const std::string& path, std::vector<uint8_t>* out, std::string* err) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    *err = "'" + path + "' is a directory, not a capture file";
    return false;
  }
  std::ifstream f(path, std::ios::binary);
  if (!f.is_open()) {
    *err = "cannot open '" + path + "': " + std::strerror(errno);
    return false;
  }
  char buf[65536];
  for (;;) {
    f.read(buf, sizeof(buf));
    const std::streamsize n = f.gcount();
    if (n > 0) out->insert(out->end(), buf, buf + n);
    if (!f) break;
  }
  if (f.bad()) {
    *err = "read error on '" + path + "'";
    return false;
  }
  return true;
}

int run(int argc, char** argv) {
  CLI::App app{"Decode a raw SICK byte stream (LMS2xx serial capture, CoLa A/B TCP payload)",
               "poleslam scan-dump"};
  std::string file, proto_text, bits_text = "reflector";
  bool json = false;
  uint16_t rssi_threshold = 0;
  app.add_option("FILE", file, "raw bytes: one direction of a TCP session or a serial capture")
      ->required();
  app.add_option("--protocol", proto_text, "lms2xx | cola-a | cola-b (default: detect)")
      ->check(CLI::IsMember({"lms2xx", "cola-a", "cola-b"}));
  app.add_option("--rssi-threshold", rssi_threshold,
                 "CoLa: RSSI at or above this flags a beam reflective (0: off)");
  app.add_option("--lms-bits", bits_text, "LMS2xx bits 13-15: ignore | fields | reflector | levels")
      ->check(CLI::IsMember({"ignore", "fields", "reflector", "levels"}));
  app.add_flag("--json", json, "one JSON object per scan, then a summary object (last line)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parse_exit(app, e);
  }
  sick::Lms2xxUpperBits bits = sick::Lms2xxUpperBits::kReflectorBit;
  if (bits_text == "ignore") bits = sick::Lms2xxUpperBits::kIgnore;
  if (bits_text == "fields") bits = sick::Lms2xxUpperBits::kFieldsDazzle;
  if (bits_text == "levels") bits = sick::Lms2xxUpperBits::kReflectorLevels;

  std::vector<uint8_t> bytes;
  std::string err;
  if (!read_all(file, &bytes, &err)) {
    std::fprintf(stderr, "poleslam scan-dump: %s\n", err.c_str());
    return 1;
  }
  Proto proto = Proto::kColaB;
  if (proto_text == "lms2xx") proto = Proto::kLms2xx;
  if (proto_text == "cola-a") proto = Proto::kColaA;
  if (proto_text.empty()) {
    // Detect: the protocol that yields the most decodable scans (ties: B, A, LMS2xx).
    uint64_t best = 0;
    for (Proto cand : {Proto::kColaB, Proto::kColaA, Proto::kLms2xx}) {
      const DumpResult d =
          dump(cand, bytes, rssi_threshold, bits, [](const hal::ScanFrame&, bool) {});
      if (d.scans > best) {
        best = d.scans;
        proto = cand;
      }
    }
    if (best == 0) {
      std::fprintf(stderr,
                   "poleslam scan-dump: %s: no SICK scan telegram found (%zu bytes; tried cola-b, "
                   "cola-a, lms2xx)\n",
                   file.c_str(), bytes.size());
      return 1;
    }
  }
  uint64_t index = 0;
  const DumpResult r =
      dump(proto, bytes, rssi_threshold, bits, [&](const hal::ScanFrame& f, bool dev) {
        ++index;
        if (!json) {
          int valid = 0, reflective = 0;
          for (int i = 0; i < f.beam_count; ++i) {
            valid += (f.flags[i] & hal::kBeamValid) ? 1 : 0;
            reflective += (f.flags[i] & hal::kBeamReflective) ? 1 : 0;
          }
          std::printf(
              "scan %llu: counter %u telegram %u time_us %u beams %u (valid %d, reflective %d) "
              "start %.4f rad step %.6f rad %.2f Hz%s\n",
              static_cast<unsigned long long>(index), f.scan_counter, f.telegram_counter,
              f.device_time_raw_us, f.beam_count, valid, reflective, f.start_angle_rad, f.step_rad,
              f.scan_frequency_hz, f.dropped_before ? " (scans missing before this one)" : "");
          return;
        }
        nlohmann::json j;
        j["type"] = "scan";
        j["index"] = index;
        j["protocol"] = proto_name(proto);
        if (dev) {
          j["scan_counter"] = f.scan_counter;
          j["telegram_counter"] = f.telegram_counter;
          j["device_time_us"] = f.device_time_raw_us;
          j["dropped_before"] = f.dropped_before;
        } else {
          j["scan_counter"] = nullptr;  // LMS2xx 0xB0 carries no device counter
          j["sequence"] = index;
        }
        j["beam_count"] = f.beam_count;
        j["start_angle_rad"] = f.start_angle_rad;
        j["step_rad"] = f.step_rad;
        j["scan_frequency_hz"] = f.scan_frequency_hz;
        nlohmann::json ranges = nlohmann::json::array(), flags = nlohmann::json::array(),
                       refl = nlohmann::json::array();
        for (int i = 0; i < f.beam_count; ++i) {
          if (f.flags[i] & hal::kBeamValid)
            ranges.push_back(f.range_m[i]);
          else
            ranges.push_back(nullptr);
          flags.push_back(f.flags[i]);
          refl.push_back((f.flags[i] & hal::kBeamReflective) != 0);
        }
        j["ranges_m"] = std::move(ranges);
        j["flags"] = std::move(flags);
        j["reflective"] = std::move(refl);
        if (f.has_rssi) {
          nlohmann::json rs = nlohmann::json::array();
          for (int i = 0; i < f.beam_count; ++i) rs.push_back(f.rssi[i]);
          j["rssi"] = std::move(rs);
        }
        std::printf("%s\n", j.dump().c_str());
      });
  if (json) {
    nlohmann::json s;
    s["type"] = "summary";
    s["file"] = file;
    s["protocol"] = proto_name(proto);
    s["scans"] = r.scans;
    s["telegrams"] = r.telegrams;
    s["rejected"] = r.rejected;
    s["undecodable"] = r.undecodable;
    s["bytes_discarded"] = r.bytes_discarded;
    s["scans_dropped"] = r.dropped;
    std::printf("%s\n", s.dump().c_str());
  } else {
    std::printf(
        "%s: %s, %llu scans, %llu telegrams, %llu rejected, %llu undecodable, %llu bytes "
        "discarded, %llu scans missing\n",
        file.c_str(), proto_name(proto), static_cast<unsigned long long>(r.scans),
        static_cast<unsigned long long>(r.telegrams), static_cast<unsigned long long>(r.rejected),
        static_cast<unsigned long long>(r.undecodable),
        static_cast<unsigned long long>(r.bytes_discarded),
        static_cast<unsigned long long>(r.dropped));
  }
  if (r.scans == 0) {
    std::fprintf(stderr, "poleslam scan-dump: %s: no %s scan telegram decoded\n", file.c_str(),
                 proto_name(proto));
    return 1;
  }
  return 0;
}

const CommandRegistrar reg("scan-dump", "decode a raw SICK LIDAR byte stream (JSON per scan)",
                           &run);

}  // namespace
}  // namespace poleslam::cli
