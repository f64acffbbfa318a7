// Shared by the SICK fuzzers: the chunked framer loop and the CoLa message/scan checks.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/scan_frame.hpp"
#include "hal/status.hpp"
#include "sick_lidar/cola.hpp"
#include "sick_lidar/framing.hpp"

namespace sick_fuzz {

using namespace poleslam::drivers::sick;

/// Feeds data[1..] to `framer` in chunks of (data[0] % 64) + 1 bytes, so torn telegrams are
/// explored too, and calls `on_telegram()` for every telegram it frames.
template <class Framer, class OnTelegram>
void feed_chunked(Framer& framer, const uint8_t* data, size_t size, OnTelegram on_telegram) {
  const size_t chunk = size > 0 ? (data[0] % 64) + 1 : 1;
  size_t off = size > 0 ? 1 : 0;
  while (off < size) {
    const size_t n = size - off < chunk ? size - off : chunk;
    const uint8_t* p = data + off;
    size_t len = n;
    for (;;) {
      const FrameEvent ev = framer.feed(&p, &len);
      if (ev == FrameEvent::kNeedMore) break;
      if (ev == FrameEvent::kTelegram) on_telegram();
    }
    off += n;
  }
}

/// One CoLa fuzz input: framer (chunked) + message parser + LMDscandata decoder on every
/// telegram, then the unframed input straight into the decoder.
template <class Framer>
int fuzz_cola(Framer& framer, ColaVariant v, const uint8_t* data, size_t size) {
  static poleslam::hal::ScanFrame frame;
  static LmdScanData meta;
  framer.reset();
  ColaDecodeOptions opt;
  opt.rssi_reflective_threshold = 100;
  feed_chunked(framer, data, size, [&] {
    const TelegramView t = framer.telegram();
    ColaMessage m;
    if (parse_cola_message(t.data, t.size, &m) == poleslam::hal::Status::kOk) {
      uint32_t value = 0;
      (void)cola_first_param(v, m, &value);
    }
    (void)decode_lmdscandata(v, t.data, t.size, opt, &meta, &frame);
  });
  // The fuzzer finds "sSN LMDscandata " quickly from the seed corpus.
  (void)decode_lmdscandata(v, data, size, opt, &meta, &frame);
  return 0;
}

}  // namespace sick_fuzz
