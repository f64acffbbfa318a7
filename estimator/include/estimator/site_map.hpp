// estimator/site_map.hpp: the map of the whole site, beyond the landmark slots of a particle.
//
// A particle carries at most kMaxLandmarks landmarks. On a site with more poles it keeps those
// around it and frees the slots of poles it has left behind (MapFullPolicy::kReplaceStale). The
// site map keeps them all: after every update it merges the most likely particle's confirmed
// landmarks (by Particle::uid), so it holds every pole the filter has confirmed, where it was
// last estimated. Before every update it hands the particles the archived poles near the scanner
// (recall(), ScanContext::recall), so that a particle coming back to a place it forgot re-finds
// its poles and is weighed against them (the loop closes) instead of mapping them afresh.
//
// The archive is one point estimate per pole (the most likely particle's at its last merge), not
// the particles' joint distribution: a restored pole starts from that estimate and covariance.
//
// Memory: init() allocates `capacity` entries and the uid index; nothing is allocated afterwards.
// Host code, used from the filter's thread only. Deterministic: the entries' order and content
// depend only on the sequence of merges.
#pragma once

#include <cstdint>
#include <memory>

#include "estimator/scan_context.hpp"
#include "estimator/sensor_pose.hpp"
#include "estimator/status.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

/// One pole of the site map (world frame).
struct SiteLandmark {
  float x_m = 0.0f;
  float y_m = 0.0f;
  float cov_xx = 0.0f, cov_xy = 0.0f, cov_yy = 0.0f;  ///< m^2
  int32_t seen_count = 0;
  int32_t id = -1;  ///< known id (data sets with ids) or -1
  uint32_t uid = 0;
  uint32_t last_merged_scan = 0;  ///< scan index at which the best particle last carried it
  /// Consecutive merges in which the pole was where the best particle's scanner should have seen
  /// it (sensor_expects) yet the particle did not carry it: a pole that is gone, or a mistaken
  /// one. Removed at UpdateParams::confirmed_max_misses, as a particle removes its landmarks.
  int32_t misses = 0;
};

struct SiteMapStats {
  uint64_t inserted = 0;        ///< poles added
  uint64_t takeovers = 0;       ///< an entry re-keyed to another uid for the same pole
  uint64_t removed_missed = 0;  ///< removed after confirmed_max_misses merges in view, unseen
  uint64_t dropped_full = 0;    ///< a confirmed landmark found no free entry (capacity)
};

class SiteMap {
 public:
  SiteMap();
  ~SiteMap();
  SiteMap(const SiteMap&) = delete;
  SiteMap& operator=(const SiteMap&) = delete;

  /// Allocates room for `capacity` poles (0: the site map is off, every call is a no-op).
  /// @return kOk, kInvalidArgument (capacity < 0 or > 1 << 20) or kOutOfMemory.
  Status init(int32_t capacity);
  /// Empties the map and its statistics (no allocation).
  void clear();
  /// Replaces the content with `poles[0, count)` in order (a fixed map: localisation reports
  /// the map it was given). Entries whose uid is 0 get uid = index + 1. No allocation.
  /// @return kOk, or kCapacity (only the first capacity() poles are kept).
  Status assign(const SiteLandmark* poles, int32_t count);

  int32_t capacity() const { return capacity_; }
  int32_t count() const { return count_; }
  /// Entry i, 0 <= i < count().
  const SiteLandmark& at(int32_t i) const { return entries_[i]; }
  const SiteMapStats& stats() const { return stats_; }

  /// Merges the most likely particle's confirmed landmarks `map[0, count)` after an update of
  /// scan `scan_index`; `sensor` is that particle's scanner pose. A landmark whose uid is known
  /// updates its entry; a new uid takes over an entry the particle does not carry that has the
  /// same known id (however far: drift does not rename a pole), or, failing that, lies within
  /// `same_pole_m` of it and has no other known id (the same pole, seen by another line of
  /// particles), else gets a new entry (counted in dropped_full when none is free). Entries the
  /// particle does not carry but should see count a miss.
  void merge(const MapLandmark* map, int32_t count, const SensorPose& sensor, const UpdateParams& u,
             float same_pole_m, uint32_t scan_index);

  /// The entries within `radius_m` of the scanner at `sensor` whose uid is not among
  /// `carried[0, carried_count)` (what the most likely particle already has), nearest first
  /// (ties: entry order), at most kMaxRecall, into *out.
  void recall(const SensorPose& sensor, float radius_m, const MapLandmark* carried,
              int32_t carried_count, RecallList* out) const;

 private:
  int32_t find(uint32_t uid) const;  ///< entry index or -1
  /// The entry a landmark of a new uid takes over (merge's rules), or -1.
  int32_t takeover_candidate(const MapLandmark& l, const MapLandmark* map, int32_t count,
                             float same2) const;
  void index_insert(uint32_t uid, int32_t entry);
  void index_erase(uint32_t uid);
  void remove_entry(int32_t i);

  int32_t capacity_ = 0;
  int32_t count_ = 0;
  std::unique_ptr<SiteLandmark[]> entries_;
  // Open addressing with linear probing: slot = uid hash, value = entry index + 1 (0 = empty).
  std::unique_ptr<uint32_t[]> index_uid_;
  std::unique_ptr<int32_t[]> index_entry_;
  uint32_t index_mask_ = 0;
  SiteMapStats stats_{};
};

}  // namespace poleslam::estimator
