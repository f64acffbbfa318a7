// libFuzzer: reflector extraction on arbitrary beams (ranges incl. NaN/Inf/negative, flags,
// angles, step, tolerances) must never read out of bounds, hang or produce non-finite
// observations.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "estimator/reflector_extraction.hpp"

namespace {
float take_float(const uint8_t*& p, size_t& n) {
  float f = 0.0f;
  if (n >= sizeof f) {
    std::memcpy(&f, p, sizeof f);
    p += sizeof f;
    n -= sizeof f;
  }
  return f;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace poleslam::estimator;
  const uint8_t* p = data;
  size_t n = size;
  ReflectorConfig cfg;
  RawScanView v;
  v.start_angle_rad = take_float(p, n);
  v.step_rad = take_float(p, n);
  cfg.width_tolerance_m = take_float(p, n);
  cfg.max_range_gap_m = take_float(p, n);
  const uint8_t knobs = n > 0 ? *p : 0;
  if (n > 0) ++p, --n;
  cfg.max_gap_beams = knobs & 3;
  cfg.min_beams = 1 + ((knobs >> 2) & 3);
  cfg.standout_search_beams = (knobs >> 4) & 3;  // 0: the standout test off
  static float range[2048];
  static uint8_t refl[2048], valid[2048];
  int32_t beams = 0;
  while (n >= 5 && beams < 2048) {
    range[beams] = take_float(p, n);
    refl[beams] = *p & 1;
    valid[beams] = (*p & 2) ? 1 : 0;
    ++p;
    --n;
    ++beams;
  }
  v.beam_count = beams;
  v.range_m = range;
  v.reflective = refl;
  v.valid = (knobs & 0x10) ? valid : nullptr;
  Scan out;
  ReflectorStats st;
  const Status s = extract_reflectors(v, cfg, &out, &st);
  if (out.count < 0 || out.count > kMaxObservations) __builtin_trap();
  if (s == Status::kOk || s == Status::kCapacity) {
    for (int32_t i = 0; i < out.count; ++i)
      if (!std::isfinite(out.obs[i].range_m) || !std::isfinite(out.obs[i].bearing_rad) ||
          !(out.obs[i].range_m > 0.0f))
        __builtin_trap();
  }
  return 0;
}
