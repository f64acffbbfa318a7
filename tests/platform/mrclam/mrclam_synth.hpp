// A small MRCLAM-format data set written to a temporary folder, for the adapter and statistics
// tests: either given file contents, or generated from a known motion, camera mount and noise.
#pragma once

#include <unistd.h>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "units/angle.hpp"

namespace poleslam::test {

/// Barcodes: subject 1 (a robot) = barcode 5, subjects 6-9 (landmarks) = barcodes 72, 27, 54,
/// 70. Landmark truth for subjects 6-9.
inline const char* kSynthBarcodes = "# Subject #    Barcode #\n1 5\n6 72\n7 27\n8 54\n9 70\n";
inline const char* kSynthLandmarks =
    "# Subject #    x [m]    y [m]    x std-dev [m]    y std-dev [m]\n"
    "6 4.0 2.0 0.0001 0.0001\n7 3.0 -1.0 0.0001 0.0001\n8 6.0 0.5 0.0001 0.0001\n"
    "9 2.0 3.0 0.0001 0.0001\n";

class TempDataset {
 public:
  explicit TempDataset(const std::string& tag) {
    static int counter = 0;
    dir_ = "/tmp/poleslam_mrclam_" + std::to_string(::getpid()) + "_" + tag + "_" +
           std::to_string(counter++);
    std::filesystem::create_directories(dir_);
    write("Barcodes.dat", kSynthBarcodes);
    write("Landmark_Groundtruth.dat", kSynthLandmarks);
  }
  ~TempDataset() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  TempDataset(const TempDataset&) = delete;
  TempDataset& operator=(const TempDataset&) = delete;

  void write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ + "/" + name) << text;
  }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
};

struct SynthOptions {
  double seconds = 60.0;
  double commanded_v_scale = 1.0;   ///< commanded speed / true speed
  double mount_x_m = 0.0;           ///< camera ahead of the robot centre
  double range_noise_m = 0.05;      ///< +- alternating range error
  double bearing_noise_rad = 0.01;  ///< +- alternating bearing error (other phase)
  /// True turn rate = commanded + (+-this, sign from a fixed pseudo-random sequence), held per
  /// 10 ms input: exactly the filter's twist noise model with sigma = this.
  double turn_noise_radps = 0.0;
  /// The same, proportional to the commanded turn rate: +- this * |omega| (sigma_w = this |w|).
  double turn_noise_rel = 0.0;
  /// The robot turns as it was commanded this long ago (a drive lag; whole 10 ms inputs).
  double command_lag_s = 0.0;
  bool write_truth = true;
};

struct SynthPose {
  double x, y, th;
};

/// Exact arc (as the adapter's consumers integrate a held twist).
inline SynthPose synth_arc(const SynthPose& p, double ds, double dth) {
  const double h = 0.5 * dth;
  const double chord = std::fabs(h) < 1e-12 ? ds : ds * std::sin(h) / h;
  double th = std::remainder(p.th + dth, units::kTwoPi);
  return SynthPose{p.x + chord * std::cos(p.th + h), p.y + chord * std::sin(p.th + h), th};
}

inline constexpr SynthPose kSynthStart{1.0, 0.5, 0.3};
inline constexpr double kSynthEpochS = 1000000000.0;

/// Robot 1 driving 0.1 m/s around loops of about 1 m radius (turn rate 0.1 +- 0.1 rad/s, period
/// 20 s) for `seconds`, odometry and truth at 100 Hz, a camera frame every 0.2 s seeing the
/// landmarks within 6 m and 0.5 rad.
inline void write_synthetic_robot(const TempDataset& d, const SynthOptions& o) {
  std::string odom = "# Time [s]    forward velocity [m/s]    angular velocity[rad/s]\n";
  std::string truth = "# Time [s]    x [m]    y [m]    orientation [rad]\n";
  std::string meas = "# Time [s]    Subject #    range [m]    bearing [rad]\n";
  const double lm[4][3] = {{72, 4.0, 2.0}, {27, 3.0, -1.0}, {54, 6.0, 0.5}, {70, 2.0, 3.0}};
  SynthPose p = kSynthStart;
  uint32_t lcg = 12345;
  int k = 0;
  char buf[160];
  const int steps = static_cast<int>(std::llround(o.seconds * 100.0));
  const int lag = static_cast<int>(std::llround(o.command_lag_s * 100.0));
  auto commanded_w = [](int i) {
    return std::round((0.1 + 0.1 * std::sin(units::kTwoPi * i / 2000.0)) * 1e6) / 1e6;
  };
  for (int i = 0; i <= steps; ++i) {
    const double t = kSynthEpochS + i * 0.01;
    const double v = 0.1;
    const double w = commanded_w(i);
    const double w_true = commanded_w(i - lag);
    std::snprintf(buf, sizeof buf, "%.3f\t%.6f\t%.6f\n", t, v * o.commanded_v_scale, w);
    odom += buf;
    std::snprintf(buf, sizeof buf, "%.3f\t%.9f\t%.9f\t%.9f\n", t, p.x, p.y, p.th);
    truth += buf;
    if (i % 20 == 10) {
      const double c = std::cos(p.th), s = std::sin(p.th);
      const double cx = p.x + c * o.mount_x_m, cy = p.y + s * o.mount_x_m;
      for (const auto& l : lm) {
        const double r = std::hypot(l[1] - cx, l[2] - cy);
        const double b = std::remainder(std::atan2(l[2] - cy, l[1] - cx) - p.th, units::kTwoPi);
        if (r > 6.0 || std::fabs(b) > 0.5) continue;
        const double er = (k % 2 == 0) ? o.range_noise_m : -o.range_noise_m;
        const double eb = ((k / 2) % 2 == 0) ? o.bearing_noise_rad : -o.bearing_noise_rad;
        ++k;
        std::snprintf(buf, sizeof buf, "%.3f\t%d\t%.6f\t%.6f\n", t, static_cast<int>(l[0]), r + er,
                      b + eb);
        meas += buf;
      }
    }
    lcg = lcg * 1664525u + 1013904223u;
    const double amp = o.turn_noise_radps + o.turn_noise_rel * std::fabs(w);
    const double n = (lcg >> 31) ? amp : -amp;
    p = synth_arc(p, v * 0.01, (w_true + n) * 0.01);
  }
  d.write("Robot1_Odometry.dat", odom);
  d.write("Robot1_Measurement.dat", meas);
  if (o.write_truth) d.write("Robot1_Groundtruth.dat", truth);
}

}  // namespace poleslam::test
