// libFuzzer: CoLa A framer (chunked by the first byte) + message parser + LMDscandata decoder.
#include <cstddef>
#include <cstdint>

#include "hal/scan_frame.hpp"
#include "sick_lidar/cola.hpp"

using namespace poleslam::drivers::sick;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static ColaAFramer framer;
  static poleslam::hal::ScanFrame frame;
  static LmdScanData meta;
  constexpr ColaVariant kV = ColaVariant::kA;
  framer.reset();
  ColaDecodeOptions opt;
  opt.rssi_reflective_threshold = 100;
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
      const TelegramView t = framer.telegram();
      ColaMessage m;
      if (parse_cola_message(t.data, t.size, &m) == poleslam::hal::Status::kOk) {
        uint32_t v = 0;
        (void)cola_first_param(kV, m, &v);
      }
      (void)decode_lmdscandata(kV, t.data, t.size, opt, &meta, &frame);
    }
    off += n;
  }
  // Unframed input straight into the decoder (the fuzzer finds "sSN LMDscandata " quickly
  // from the seed corpus).
  (void)decode_lmdscandata(kV, data, size, opt, &meta, &frame);
  return 0;
}
