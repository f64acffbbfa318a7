// platform/mapio/map_file.hpp: pole maps that outlive a run (docs/map_format.md).
//
// A map file is text: a version line, key/value lines, an optional pose, one line per pole and
// a closing line with the pole count and a CRC-32 of everything before it. Writing goes through
// platform::write_file_atomically (the old map or the new one, never a part); reading checks the
// version, every field, the count and the checksum, and says what is wrong on which line.
//
// The map carries any number of poles up to kMaxMapPoles: a SLAM particle holds kMaxLandmarks,
// but a site mapped in parts (and the shared map of localisation) holds far more.
//
// Host code: allocates (std::vector, std::string); not for the estimator's step. Threading: the
// functions are reentrant; one writer per file at a time.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "estimator/filter.hpp"
#include "estimator/types.hpp"

namespace poleslam::mapio {

constexpr int32_t kMapFormatVersion = 1;
/// Sanity limit of a reader (a bigger file is refused, not read into memory).
constexpr int32_t kMaxMapPoles = 100000;
constexpr size_t kMaxMapFileBytes = 16u << 20;

/// One pole in the map (world) frame.
struct MapPole {
  int32_t id = -1;  ///< >= 0: the pole's id (known id or index), -1: none
  double x_m = 0.0;
  double y_m = 0.0;
  double cov_xx_m2 = 0.0;  ///< position covariance (0 when the map has none, thesis mode)
  double cov_xy_m2 = 0.0;
  double cov_yy_m2 = 0.0;
  int32_t seen_count = 0;  ///< sightings behind the estimate (>= 0)
};

/// The robot's pose when the map was saved: where a restart on this map may begin.
struct SavedPose {
  bool valid = false;
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
};

struct PoleMap {
  std::vector<MapPole> poles;
  SavedPose pose;
  uint64_t stamp_us = 0;  ///< the saving process's monotonic clock at the estimate
  std::string source;     ///< what made it: "slam", "localisation", "merged", ... (a word)
  std::string mode;       ///< the filter mode that made it ("fastslam1", "thesis"), may be ""
  /// Further key/value pairs (written as `meta,KEY,VALUE`, read back in order).
  std::vector<std::pair<std::string, std::string>> meta;
};

/// The best particle's reported (confirmed) landmarks and the pose of one estimate.
PoleMap map_from_estimate(const estimator::Estimate& estimate, const char* source,
                          const char* mode);

/// What a saved map of a running filter holds: every pole it has confirmed (its site map, which
/// may hold far more than a particle's slots), or the best particle's map while the site map is
/// empty or off; the latest pose; mode from the filter's configuration.
PoleMap map_from_filter(const estimator::Filter& filter, const char* source);

/// The poles as the estimator's map type (estimator::Localizer::set_map): position, covariance,
/// seen count and id (uid left 0).
std::vector<estimator::SiteLandmark> site_landmarks(const PoleMap& map);

/// The file's text. Numbers round-trip exactly (shortest form that reads back to the same
/// double). Fails (false, *error) only for a map that cannot be written: a non-finite number, a
/// negative seen count or variance, a key or word with a comma or newline, too many poles.
bool encode_map(const PoleMap& map, std::string* text, std::string* error);

/// Parses and checks a map file's text. `name` prefixes errors ("site.map:12: ...").
/// @return false with *error for anything but a complete, intact map of a version it reads.
bool decode_map(const std::string& text, const std::string& name, PoleMap* map, std::string* error);

/// encode_map + platform::write_file_atomically. Errors name the file and the failing call.
bool save_map_file(const std::string& path, const PoleMap& map, std::string* error);
enum class LoadStatus : uint8_t {
  kOk = 0,
  kMissing,  ///< no such file
  kIoError,  ///< it exists but cannot be read (permissions, a folder, too large)
  kCorrupt,  ///< read, but not an intact map of a version this build reads
};
/// platform::read_file + decode_map. *error names the file (and the line) on failure.
LoadStatus load_map_file(const std::string& path, PoleMap* map, std::string* error);

/// CRC-32 (IEEE 802.3, zlib's crc32) of the bytes, as in the closing line.
uint32_t map_crc32(const char* data, size_t len);

}  // namespace poleslam::mapio
