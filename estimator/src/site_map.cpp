#include "estimator/site_map.hpp"

#include <new>

namespace poleslam::estimator {
namespace {

constexpr int32_t kMaxSiteCapacity = 1 << 20;

/// Fibonacci hashing: the top bits of uid * 2^32 / phi.
uint32_t hash_slot(uint32_t uid, uint32_t mask, int32_t bits) {
  return bits == 0 ? 0u : ((uid * 0x9E3779B1u) >> (32 - bits)) & mask;
}

int32_t bits_for(uint32_t size) {
  int32_t b = 0;
  while ((1u << b) < size) ++b;
  return b;
}

bool carried_uid(const MapLandmark* map, int32_t count, uint32_t uid) {
  for (int32_t k = 0; k < count; ++k) {
    if (map[k].uid == uid) return true;
  }
  return false;
}

/// The point (x, y) of the world in the scanner frame of `s`.
void to_sensor(const SensorPose& s, float x, float y, float* lx, float* ly) {
  const float dx = x - s.x_m;
  const float dy = y - s.y_m;
  *lx = s.c * dx + s.s * dy;
  *ly = -s.s * dx + s.c * dy;
}

}  // namespace

SiteMap::SiteMap() = default;
SiteMap::~SiteMap() = default;

Status SiteMap::init(int32_t capacity) {
  if (capacity < 0 || capacity > kMaxSiteCapacity) return Status::kInvalidArgument;
  capacity_ = 0;
  count_ = 0;
  entries_.reset();
  index_uid_.reset();
  index_entry_.reset();
  index_mask_ = 0;
  stats_ = SiteMapStats{};
  if (capacity == 0) return Status::kOk;
  // A load factor of at most 1/2 keeps the probe sequences short.
  uint32_t size = 1;
  while (size < 2u * static_cast<uint32_t>(capacity)) size <<= 1;
  entries_.reset(new (std::nothrow) SiteLandmark[capacity]);
  index_uid_.reset(new (std::nothrow) uint32_t[size]);
  index_entry_.reset(new (std::nothrow) int32_t[size]);
  if (!entries_ || !index_uid_ || !index_entry_) {
    entries_.reset();
    index_uid_.reset();
    index_entry_.reset();
    return Status::kOutOfMemory;
  }
  index_mask_ = size - 1;
  capacity_ = capacity;
  clear();
  return Status::kOk;
}

void SiteMap::clear() {
  count_ = 0;
  stats_ = SiteMapStats{};
  if (capacity_ == 0) return;
  for (uint32_t i = 0; i <= index_mask_; ++i) {
    index_uid_[i] = 0;
    index_entry_[i] = 0;
  }
}

Status SiteMap::assign(const SiteLandmark* poles, int32_t count) {
  clear();
  const int32_t n = count < capacity_ ? count : capacity_;
  for (int32_t i = 0; i < n; ++i) {
    SiteLandmark l = poles[i];
    if (l.uid == 0) l.uid = static_cast<uint32_t>(i) + 1u;
    entries_[i] = l;
    index_insert(l.uid, i);
    count_ = i + 1;
  }
  return n == count ? Status::kOk : Status::kCapacity;
}

int32_t SiteMap::find(uint32_t uid) const {
  if (capacity_ == 0) return -1;
  const int32_t bits = bits_for(index_mask_ + 1);
  for (uint32_t i = hash_slot(uid, index_mask_, bits);; i = (i + 1) & index_mask_) {
    if (index_entry_[i] == 0) return -1;
    if (index_uid_[i] == uid) return index_entry_[i] - 1;
  }
}

void SiteMap::index_insert(uint32_t uid, int32_t entry) {
  const int32_t bits = bits_for(index_mask_ + 1);
  for (uint32_t i = hash_slot(uid, index_mask_, bits);; i = (i + 1) & index_mask_) {
    if (index_entry_[i] == 0 || index_uid_[i] == uid) {
      index_uid_[i] = uid;
      index_entry_[i] = entry + 1;
      return;
    }
  }
}

void SiteMap::index_erase(uint32_t uid) {
  const int32_t bits = bits_for(index_mask_ + 1);
  uint32_t i = hash_slot(uid, index_mask_, bits);
  while (index_entry_[i] != 0 && index_uid_[i] != uid) i = (i + 1) & index_mask_;
  if (index_entry_[i] == 0) return;
  // Backward-shift deletion: move later members of the probe run into the hole when their home
  // slot does not lie (cyclically) between the hole and them.
  uint32_t j = i;
  for (;;) {
    j = (j + 1) & index_mask_;
    if (index_entry_[j] == 0) break;
    const uint32_t home = hash_slot(index_uid_[j], index_mask_, bits);
    const bool between = (i <= j) ? (i < home && home <= j) : (i < home || home <= j);
    if (between) continue;
    index_uid_[i] = index_uid_[j];
    index_entry_[i] = index_entry_[j];
    i = j;
  }
  index_uid_[i] = 0;
  index_entry_[i] = 0;
}

void SiteMap::remove_entry(int32_t i) {
  index_erase(entries_[i].uid);
  const int32_t last = count_ - 1;
  if (i != last) {
    entries_[i] = entries_[last];
    index_insert(entries_[i].uid, i);
  }
  count_ = last;
}

int32_t SiteMap::takeover_candidate(const MapLandmark& l, const MapLandmark* map, int32_t count,
                                    float same2) const {
  if (l.id >= 0) {
    // A known id names the pole whatever the drift: the entry of the same id that the particle
    // does not carry is that pole (by distance alone a loop closed after more than same_pole_m
    // of drift would archive the pole twice).
    for (int32_t i = 0; i < count_; ++i) {
      if (entries_[i].id == l.id && !carried_uid(map, count, entries_[i].uid)) return i;
    }
  }
  // Another line of particles may have mapped this pole under another uid: the nearest entry
  // within same_pole_m that the particle does not carry is that pole. An entry with another
  // known id is another pole, however near.
  int32_t e = -1;
  float best2 = same2;
  for (int32_t i = 0; i < count_; ++i) {
    if (l.id >= 0 && entries_[i].id >= 0 && entries_[i].id != l.id) continue;
    const float dx = entries_[i].x_m - l.x_m;
    const float dy = entries_[i].y_m - l.y_m;
    const float d2 = dx * dx + dy * dy;
    if (d2 < best2 && !carried_uid(map, count, entries_[i].uid)) {
      best2 = d2;
      e = i;
    }
  }
  return e;
}

void SiteMap::merge(const MapLandmark* map, int32_t count, const SensorPose& sensor,
                    const UpdateParams& u, float same_pole_m, uint32_t scan_index) {
  if (capacity_ == 0) return;
  const float same2 = same_pole_m * same_pole_m;
  for (int32_t k = 0; k < count; ++k) {
    const MapLandmark& l = map[k];
    int32_t e = find(l.uid);
    if (e < 0) {
      e = takeover_candidate(l, map, count, same2);
      if (e >= 0) {
        index_erase(entries_[e].uid);
        index_insert(l.uid, e);
        stats_.takeovers++;
      } else if (count_ < capacity_) {
        e = count_++;
        index_insert(l.uid, e);
        stats_.inserted++;
      } else {
        stats_.dropped_full++;
        continue;
      }
    }
    SiteLandmark& s = entries_[e];
    s.x_m = l.x_m;
    s.y_m = l.y_m;
    s.cov_xx = l.cov_xx;
    s.cov_xy = l.cov_xy;
    s.cov_yy = l.cov_yy;
    s.seen_count = l.seen_count;
    s.id = l.id;
    s.uid = l.uid;
    s.last_merged_scan = scan_index;
    s.misses = 0;
  }
  // Poles the particle should see but does not carry. Backwards, so that a removal (which moves
  // the last entry into the hole) only moves an entry already visited.
  for (int32_t i = count_ - 1; i >= 0; --i) {
    SiteLandmark& s = entries_[i];
    if (s.last_merged_scan == scan_index) continue;  // carried: merged above
    float lx;
    float ly;
    to_sensor(sensor, s.x_m, s.y_m, &lx, &ly);
    if (!sensor_expects(lx, ly, u)) continue;
    s.misses += 1;
    if (s.misses >= u.confirmed_max_misses) {
      remove_entry(i);
      stats_.removed_missed++;
    }
  }
}

void SiteMap::recall(const SensorPose& sensor, float radius_m, const MapLandmark* carried,
                     int32_t carried_count, RecallList* out) const {
  out->count = 0;
  if (capacity_ == 0) return;
  const float r2 = radius_m * radius_m;
  float best_d2[kMaxRecall];
  int32_t best_i[kMaxRecall];
  int32_t n = 0;
  for (int32_t i = 0; i < count_; ++i) {
    const SiteLandmark& s = entries_[i];
    const float dx = s.x_m - sensor.x_m;
    const float dy = s.y_m - sensor.y_m;
    const float d2 = dx * dx + dy * dy;
    if (d2 > r2) continue;
    if (n == kMaxRecall && d2 >= best_d2[n - 1]) continue;
    if (carried_uid(carried, carried_count, s.uid)) continue;
    // Insertion into the sorted list of the nearest (a later entry never passes an equal one).
    int32_t at = n < kMaxRecall ? n++ : n - 1;
    while (at > 0 && best_d2[at - 1] > d2) {
      best_d2[at] = best_d2[at - 1];
      best_i[at] = best_i[at - 1];
      --at;
    }
    best_d2[at] = d2;
    best_i[at] = i;
  }
  for (int32_t r = 0; r < n; ++r) {
    const SiteLandmark& s = entries_[best_i[r]];
    out->x_m[r] = s.x_m;
    out->y_m[r] = s.y_m;
    out->pxx[r] = s.cov_xx;
    out->pxy[r] = s.cov_xy;
    out->pyy[r] = s.cov_yy;
    out->seen[r] = s.seen_count;
    out->id[r] = s.id;
    out->uid[r] = s.uid;
  }
  out->count = n;
}

}  // namespace poleslam::estimator
