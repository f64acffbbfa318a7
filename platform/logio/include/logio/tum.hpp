// platform/logio/tum.hpp: planar trajectories in the TUM RGB-D format, which evo, the TUM
// benchmark scripts and most SLAM evaluation tools read.
//
// One pose per line, space separated: `t x y z qx qy qz qw`
//   t   seconds, printed with exactly six decimals (microseconds) from the integer stamp plus
//       the writer's time offset, so stamps of a data set's epoch clock survive unrounded;
//   x y metres; z = 0 (the filter is planar);
//   q   the unit quaternion of the rotation by theta about z: (0, 0, sin(theta/2), cos(theta/2)).
// Lines starting with '#' are comments. Writer and reader are host tooling (allocation is fine);
// one instance per thread.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

namespace poleslam::logio {

/// One planar pose with its stamp (microseconds of the run's clock).
struct TumPose {
  uint64_t stamp_us = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
};

/// Streams poses to a caller-owned stream. `time_offset_us` is added to every stamp (for
/// instance the epoch time of a data set's t = 0).
class TumWriter {
 public:
  explicit TumWriter(std::ostream* out, uint64_t time_offset_us = 0);
  void comment(const std::string& text);  ///< '# text' (newlines become spaces)
  void pose(const TumPose& p);
  /// false once any write failed.
  bool ok() const;

 private:
  std::ostream* out_;
  uint64_t offset_us_;
};

/// Writes a whole trajectory to `path` (created or truncated). @return false with *error.
bool write_tum_file(const std::string& path, const std::vector<TumPose>& poses,
                    uint64_t time_offset_us, const std::string& comment, std::string* error);

/// One line of a TUM file as read back: the time in seconds and the full 3D pose.
struct TumLine {
  double t_s = 0.0;
  double x = 0.0, y = 0.0, z = 0.0;
  double qx = 0.0, qy = 0.0, qz = 0.0, qw = 1.0;
};

/// Reads every pose line of a TUM file. Comments and blank lines are skipped. @return false with
/// *error "NAME:LINE: what" for a line without 8 numbers or with a non-finite one.
bool read_tum(std::istream* in, const std::string& name, std::vector<TumLine>* out,
              std::string* error);

/// Heading (yaw about z, in (-pi, pi]) of a quaternion.
double tum_yaw_rad(const TumLine& l);

}  // namespace poleslam::logio
