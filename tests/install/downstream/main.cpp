// Downstream consumer of an installed PoleSLAM: drives the CPU filter straight ahead for one
// metre and decodes one encoder frame. Exits 0 and prints "downstream ok" when both behave.

// Checked before any PoleSLAM header (capacity.hpp has defaults): the package itself must pass
// the capacities the libraries were built with, or the types here would not match theirs.
#if !defined(POLESLAM_MAX_LANDMARKS) || !defined(POLESLAM_MAX_OBSERVATIONS)
#error "the installed package must carry the capacities the library was built with"
#endif

#include <cmath>
#include <cstdio>

#include "can_encoder/encoder_decoder.hpp"
#include "estimator/particle_filter_cpu.hpp"

namespace est = poleslam::estimator;

int main() {
  est::FilterConfig cfg;
  cfg.particles = 64;
  est::ParticleFilterCpu filter;
  if (filter.init(cfg) != est::Status::kOk) {
    std::fprintf(stderr, "downstream: filter init failed\n");
    return 1;
  }
  // 1 m straight ahead: 10 inputs of 0.1 m (wheel radius 0.10 m -> 1 rad per wheel each).
  for (int i = 1; i <= 10; ++i) {
    est::WheelInput in;
    in.stamp_us = static_cast<uint64_t>(i) * 100000u;
    in.left_rad = 1.0f;
    in.right_rad = 1.0f;
    if (filter.predict(in) != est::Status::kOk) {
      std::fprintf(stderr, "downstream: predict failed\n");
      return 1;
    }
  }
  const est::Pose2& p = filter.estimate().pose;
  if (!(std::fabs(p.x_m - 1.0f) < 0.2f && std::fabs(p.y_m) < 0.2f)) {
    std::fprintf(stderr, "downstream: pose (%g, %g) is not near (1, 0)\n", p.x_m, p.y_m);
    return 1;
  }

  namespace ce = poleslam::drivers::can_encoder;
  ce::Config dc;
  const char* why = nullptr;
  if (ce::EncoderDecoder::validate(dc, &why) != poleslam::hal::Status::kOk) {
    std::fprintf(stderr, "downstream: decoder config: %s\n", why);
    return 1;
  }
  ce::EncoderDecoder decoder(dc);
  poleslam::hal::CanFrame sync;
  sync.id = ce::kCobSync;
  sync.dlc = 1;
  sync.data[0] = 1;
  sync.stamp_us = 1000;
  poleslam::hal::WheelIncrement inc;
  const poleslam::hal::Status s = decoder.on_frame(sync, &inc);
  if (s != poleslam::hal::Status::kWouldBlock || decoder.stats().sync_frames != 1) {
    std::fprintf(stderr, "downstream: SYNC not decoded (%s)\n", poleslam::hal::to_string(s));
    return 1;
  }
  std::printf("downstream ok: pose (%.3f, %.3f), %d landmark slots\n", p.x_m, p.y_m,
              est::kMaxLandmarks);
  return 0;
}
