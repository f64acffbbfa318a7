// estimator/sensor_pose.hpp: where the scanner is, for a robot pose (shared by the per-particle
// updates and the host-side site map).
#pragma once

#include "estimator/hd.hpp"
#include "estimator/scan_context.hpp"
#include "estimator/types.hpp"

namespace poleslam::estimator {

/// The scanner in the world: its origin and the cosine and sine of its heading.
struct SensorPose {
  float x_m;
  float y_m;
  float c;
  float s;
};

/// The scanner's pose for a robot at `pose` whose heading has cosine c and sine s. With a zero
/// mount (make_update_params gives cos 1, sin 0) this is the robot's pose, bit for bit.
PS_HD_INLINE SensorPose sensor_pose(const Pose2& pose, float c, float s, const UpdateParams& u) {
  SensorPose o;
  o.x_m = pose.x_m + (c * u.mount_x_m - s * u.mount_y_m);
  o.y_m = pose.y_m + (s * u.mount_x_m + c * u.mount_y_m);
  o.c = c * u.mount_cos - s * u.mount_sin;
  o.s = s * u.mount_cos + c * u.mount_sin;
  return o;
}

/// Whether a point at (x, y) of the scanner frame is where the scanner can be trusted to see a
/// pole: inside the range limits less view_margin_m and the field of view less view_margin_rad
/// (UpdateParams::cos_half_fov). The per-particle miss test and the site map use the same rule.
PS_HD_INLINE bool sensor_expects(float x, float y, const UpdateParams& u) {
  const float max_r = u.max_range_m - u.view_margin_m;
  const float max_r2 = max_r > 0.0f ? max_r * max_r : 0.0f;
  const float min_r2 = u.min_range_m * u.min_range_m;
  const float ch = u.cos_half_fov;
  const float r2 = x * x + y * y;
  const bool narrow = ch >= 0.0f;  // field of view up to 180 degrees
  const bool front = x >= 0.0f;
  const bool cone = narrow ? x * x >= r2 * ch * ch : x * x <= r2 * ch * ch;
  const bool in_field = narrow ? (front & cone) : (front | cone);
  return (r2 >= min_r2) & (r2 <= max_r2) & in_field;
}

}  // namespace poleslam::estimator
