#include <cmath>

#include "emulators/scan_source.hpp"

namespace poleslam::emulators {

bool SyntheticScanSource::next_scan(hal::ScanFrame* out) {
  ++n_;
  const uint16_t count =
      cfg_.beam_count > hal::ScanFrame::kMaxBeams ? hal::ScanFrame::kMaxBeams : cfg_.beam_count;
  out->beam_count = count;
  out->start_angle_rad = cfg_.start_angle_rad;
  out->step_rad = cfg_.step_rad;
  out->has_rssi = true;
  for (uint16_t i = 0; i < count; ++i) {
    const double a =
        static_cast<double>(cfg_.start_angle_rad) + i * static_cast<double>(cfg_.step_rad);
    const double dx = std::cos(a), dy = std::sin(a);
    double best = cfg_.wall_radius_m;
    bool pole = false;
    for (const Pole& p : cfg_.poles) {
      const double b = dx * p.x_m + dy * p.y_m;
      const double c = p.x_m * p.x_m + p.y_m * p.y_m - p.radius_m * p.radius_m;
      const double disc = b * b - c;
      if (disc < 0.0) continue;
      const double t = b - std::sqrt(disc);
      if (t > 0.0 && t < best) {
        best = t;
        pole = true;
      }
    }
    if (static_cast<int32_t>(i) == cfg_.over_range_beam) {
      out->range_m[i] = 0.0f;
      out->flags[i] = hal::kBeamOverRange;
      out->rssi[i] = 0;
      continue;
    }
    out->range_m[i] = static_cast<float>(best);
    out->flags[i] = static_cast<uint8_t>(hal::kBeamValid | (pole ? hal::kBeamReflective : 0));
    out->rssi[i] = pole ? cfg_.rssi_pole : cfg_.rssi_wall;
  }
  return true;
}

}  // namespace poleslam::emulators
