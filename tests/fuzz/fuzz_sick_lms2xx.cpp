// libFuzzer: LMS2xx framer (every split the input suggests) + telegram parse + 0xB0 decoder.
#include <cstddef>
#include <cstdint>

#include "hal/scan_frame.hpp"
#include "sick_fuzz.hpp"
#include "sick_lidar/lms2xx.hpp"

using namespace poleslam::drivers::sick;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Lms2xxFramer framer(true);
  static poleslam::hal::ScanFrame frame;
  framer.reset();
  sick_fuzz::feed_chunked(framer, data, size, [&] {
    Lms2xxTelegram t;
    if (parse_lms2xx(framer.telegram(), true, &t) != poleslam::hal::Status::kOk) __builtin_trap();
    Lms2xxDecodeOptions opt;
    opt.upper_bits = static_cast<Lms2xxUpperBits>(t.command & 3);
    (void)decode_lms2xx_scan(t.data, t.data_len, opt, &frame);
    Lms2xxStatus st;
    (void)decode_lms2xx_status(t.data, t.data_len, &st);
  });
  // The raw input as a B0 payload as well (decoder on unframed bytes).
  Lms2xxDecodeOptions opt;
  (void)decode_lms2xx_scan(data, size, opt, &frame);
  return 0;
}
