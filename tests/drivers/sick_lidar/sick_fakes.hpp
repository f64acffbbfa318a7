// The SICK tests' shared pieces: the fakes they use (from tests/fakes), a framer feed loop
// shared by the framer tests, and CoLa B telegrams as a device sends them.
#pragma once

#include <doctest/doctest.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "emulators/scan_source.hpp"
#include "emulators/sick_emulators.hpp"
#include "fakes/fake_clock.hpp"
#include "fakes/scripted_stream.hpp"
#include "sick_lidar/cola.hpp"
#include "sick_lidar/framing.hpp"

namespace poleslam::test {

/// `payload` in a CoLa B frame.
inline std::vector<uint8_t> cola_b(const std::string& payload) {
  std::vector<uint8_t> out(payload.size() + 9);
  out.resize(drivers::sick::frame_cola_b(reinterpret_cast<const uint8_t*>(payload.data()),
                                         payload.size(), out.data(), out.size()));
  return out;
}

/// One synthetic sSN scan telegram (CoLa B, or CoLa A) with the given counters.
inline std::vector<uint8_t> scan_telegram(uint16_t counter, uint32_t time_us, bool ascii = false) {
  static emulators::SyntheticScanSource src;
  static hal::ScanFrame f;
  static uint8_t payload[40000];
  REQUIRE(src.next_scan(&f));
  emulators::LmdCounters c;
  c.scan_counter = counter;
  c.telegram_counter = counter;
  c.time_since_startup_us = time_us;
  const size_t n =
      emulators::encode_lmdscandata_payload(ascii, "sSN", f, c, payload, sizeof(payload));
  std::vector<uint8_t> out(n + 9);
  out.resize(ascii ? drivers::sick::frame_cola_a(payload, n, out.data(), out.size())
                   : drivers::sick::frame_cola_b(payload, n, out.data(), out.size()));
  return out;
}

/// The fake CoLa B device's answer to a host write: when it is "sEN LMDscandata 1", queues the
/// "sEA LMDscandata 1" reply. @return true when it was.
inline bool ack_stream_enable(ScriptedStream& s, const uint8_t* p, size_t n) {
  const std::string w(reinterpret_cast<const char*>(p), n);
  if (w.find("sEN LMDscandata \x01") == std::string::npos) return false;
  s.push(cola_b(std::string("sEA LMDscandata \x01", 17)));
  return true;
}

/// Feeds `bytes` to a framer in pieces cut at `cuts` (sorted offsets) and counts events.
struct FrameCounts {
  int telegrams = 0, rejected = 0, acks = 0, naks = 0;
};

/// Feeds `bytes` to `framer` in pieces cut at `cuts` (sorted offsets), calling `on_event(ev)`
/// for every event but kNeedMore. @return bytes left unconsumed (a framer must take them all).
template <class Framer, class OnEvent>
size_t feed_pieces(Framer& framer, const std::vector<uint8_t>& bytes, std::vector<size_t> cuts,
                   OnEvent on_event) {
  size_t left = 0;
  cuts.push_back(bytes.size());
  size_t from = 0;
  for (size_t cut : cuts) {
    const uint8_t* p = bytes.data() + from;
    size_t len = cut - from;
    for (;;) {
      const drivers::sick::FrameEvent ev = framer.feed(&p, &len);
      if (ev == drivers::sick::FrameEvent::kNeedMore) break;
      on_event(ev);
    }
    left += len;
    from = cut;
  }
  return left;
}

}  // namespace poleslam::test
