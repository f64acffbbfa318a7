// libFuzzer: LMS2xx framer (every split the input suggests) + telegram parse + 0xB0 decoder.
#include <cstddef>
#include <cstdint>

#include "hal/scan_frame.hpp"
#include "sick_lidar/lms2xx.hpp"

using namespace poleslam::drivers::sick;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Lms2xxFramer framer(true);
  static poleslam::hal::ScanFrame frame;
  framer.reset();
  // The first byte picks the chunk size, so torn telegrams are explored too.
  const size_t chunk = size > 0 ? (data[0] % 64) + 1 : 1;
  size_t off = size > 0 ? 1 : 0;
  while (off < size) {
    const size_t n = size - off < chunk ? size - off : chunk;
    const uint8_t* p = data + off;
    size_t len = n;
    for (;;) {
      const FrameEvent ev = framer.feed(&p, &len);
      if (ev == FrameEvent::kNeedMore) break;
      if (ev != FrameEvent::kTelegram) continue;
      Lms2xxTelegram t;
      if (parse_lms2xx(framer.telegram(), true, &t) != poleslam::hal::Status::kOk) __builtin_trap();
      Lms2xxDecodeOptions opt;
      opt.upper_bits = static_cast<Lms2xxUpperBits>(t.command & 3);
      (void)decode_lms2xx_scan(t.data, t.data_len, opt, &frame);
      Lms2xxStatus st;
      (void)decode_lms2xx_status(t.data, t.data_len, &st);
    }
    off += n;
  }
  // The raw input as a B0 payload as well (decoder on unframed bytes).
  Lms2xxDecodeOptions opt;
  (void)decode_lms2xx_scan(data, size, opt, &frame);
  return 0;
}
