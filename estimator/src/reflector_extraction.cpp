// Reflector extraction: clusters of reflective beams -> pole centres in the scanner frame.
// Allocation-free and exception-free (estimator rules); the geometry is in the header.
#include "estimator/reflector_extraction.hpp"

#include <cmath>

#include "estimator/angle.hpp"

namespace poleslam::estimator {
namespace {

bool finite(float v) {
  return std::isfinite(v);
}

bool config_ok(const ReflectorConfig& c) {
  return finite(c.pole_radius_m) && c.pole_radius_m > 0.0f && finite(c.max_range_gap_m) &&
         c.max_range_gap_m >= 0.0f && c.max_gap_beams >= 0 && finite(c.width_tolerance_m) &&
         finite(c.narrow_tolerance_m) && c.min_beams >= 1 && finite(c.min_range_m) &&
         finite(c.min_standout_m) && c.standout_search_beams >= 0 && finite(c.max_range_m) &&
         c.max_range_m > c.min_range_m;
}

struct Extractor {
  const RawScanView& scan;
  const ReflectorConfig& cfg;
  Scan* out;
  ReflectorStats* st;

  float angle(int32_t i) const {
    return scan.start_angle_rad + static_cast<float>(i) * scan.step_rad;
  }

  /// A beam that may belong to a cluster.
  bool usable(int32_t i) {
    if (scan.reflective[i] == 0) return false;
    if (scan.valid != nullptr && scan.valid[i] == 0) return false;
    const float r = scan.range_m[i];
    if (!finite(r) || !(r > 0.0f)) {
      ++st->invalid_beams;
      return false;
    }
    return true;
  }

  void finish(int32_t first, int32_t last, int32_t hits) {
    ++st->clusters;
    if (hits < cfg.min_beams) {
      ++st->rejected_narrow;
      return;
    }
    if (first == 0 || last == scan.beam_count - 1) {
      ++st->rejected_edge;
      return;
    }
    const float R = cfg.pole_radius_m;
    const float phi = 0.5f * (angle(first) + angle(last));
    float sum_d = 0.0f;
    int32_t n = 0;
    for (int32_t i = first; i <= last; ++i) {
      if (!usable_quiet(i)) continue;
      const float r = scan.range_m[i];
      const float d = angle(i) - phi;
      const float lateral = r * std::sin(d);
      const float depth2 = R * R - lateral * lateral;
      sum_d += r * std::cos(d) + (depth2 > 0.0f ? std::sqrt(depth2) : 0.0f);
      ++n;
    }
    if (n == 0) return;  // cannot happen: first is usable
    const float D = sum_d / static_cast<float>(n);
    if (!(D >= cfg.min_range_m && D <= cfg.max_range_m)) {
      ++st->rejected_range;
      return;
    }
    const float step = std::fabs(scan.step_rad);
    const float span = static_cast<float>(last - first);
    if (span * step * D > 2.0f * R + cfg.width_tolerance_m) {
      ++st->rejected_width;
      return;
    }
    if ((span + 2.0f) * step * D < 2.0f * R - cfg.narrow_tolerance_m) {
      ++st->rejected_narrow;
      return;
    }
    if (!stands_out(first, last)) {
      ++st->rejected_flush;
      return;
    }
    ++st->accepted;
    if (out->count >= kMaxObservations) {
      ++st->dropped_capacity;
      return;
    }
    Observation& o = out->obs[out->count++];
    // The scanner frame, as the filter takes it (it applies the mount itself).
    o.range_m = D;
    o.bearing_rad = wrap_angle(phi);
    o.known_id = -1;
  }

  /// A beam whose range is a measurement (reflective or not).
  bool measured(int32_t i) const {
    if (scan.valid != nullptr && scan.valid[i] == 0) return false;
    const float r = scan.range_m[i];
    return finite(r) && r > 0.0f;
  }

  /// The nearest measured beam beside the cluster on one side (dir -1 or +1) is at least
  /// min_standout_m beyond the cluster's nearest hit; a side with no measured beam within
  /// standout_search_beams (nothing in range, dropouts) passes.
  bool side_clear(int32_t edge, int32_t dir, float nearest_m) const {
    for (int32_t k = 1; k <= cfg.standout_search_beams; ++k) {
      const int32_t i = edge + dir * k;
      if (i < 0 || i >= scan.beam_count) return true;
      if (measured(i)) return scan.range_m[i] >= nearest_m + cfg.min_standout_m;
    }
    return true;
  }

  bool stands_out(int32_t first, int32_t last) const {
    if (cfg.standout_search_beams == 0) return true;
    float nearest = scan.range_m[first];
    for (int32_t i = first + 1; i <= last; ++i) {
      if (usable_quiet(i) && scan.range_m[i] < nearest) nearest = scan.range_m[i];
    }
    return side_clear(first, -1, nearest) && side_clear(last, +1, nearest);
  }

  /// usable() without counting (second pass over a cluster).
  bool usable_quiet(int32_t i) const {
    if (scan.reflective[i] == 0) return false;
    if (scan.valid != nullptr && scan.valid[i] == 0) return false;
    const float r = scan.range_m[i];
    return finite(r) && r > 0.0f;
  }

  void run() {
    int32_t first = -1, last = -1, hits = 0;
    for (int32_t i = 0; i < scan.beam_count; ++i) {
      if (!usable(i)) continue;
      if (first >= 0) {
        const bool near_index = (i - last - 1) <= cfg.max_gap_beams;
        const bool near_range =
            std::fabs(scan.range_m[i] - scan.range_m[last]) <= cfg.max_range_gap_m;
        if (near_index && near_range) {
          last = i;
          ++hits;
          continue;
        }
        finish(first, last, hits);
      }
      first = last = i;
      hits = 1;
    }
    if (first >= 0) finish(first, last, hits);
  }
};

}  // namespace

Status extract_reflectors(const RawScanView& scan, const ReflectorConfig& config, Scan* out,
                          ReflectorStats* stats) {
  ReflectorStats local;
  ReflectorStats* st = stats != nullptr ? stats : &local;
  *st = ReflectorStats{};
  if (out == nullptr) return Status::kInvalidArgument;
  out->count = 0;
  out->stamp_us = scan.stamp_us;
  if (scan.beam_count < 0 || !finite(scan.start_angle_rad) || !finite(scan.step_rad) ||
      (scan.beam_count > 1 && scan.step_rad == 0.0f) || !config_ok(config))
    return Status::kInvalidArgument;
  if (scan.beam_count == 0) return Status::kOk;
  if (scan.range_m == nullptr || scan.reflective == nullptr) return Status::kInvalidArgument;
  Extractor x{scan, config, out, st};
  x.run();
  return st->dropped_capacity > 0 ? Status::kCapacity : Status::kOk;
}

}  // namespace poleslam::estimator
