// libFuzzer: the MRCLAM adapter on arbitrary files. The input is split at the first two '|'
// bytes into RobotN_Odometry.dat, RobotN_Measurement.dat and a ground-truth file, written to a
// per-process folder beside fixed Barcodes.dat and Landmark_Groundtruth.dat. Properties: never
// crashes; every record it yields is finite and in time order; the counts add up (at a clean
// end of the files).
#include <unistd.h>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "mrclam/dataset.hpp"

namespace {

const std::string& folder() {
  static const std::string dir = [] {
    const std::string d = "/tmp/poleslam_fuzz_mrclam_" + std::to_string(::getpid());
    std::filesystem::create_directories(d);
    std::ofstream(d + "/Barcodes.dat") << "1 5\n2 14\n6 72\n7 27\n8 54\n";
    std::ofstream(d + "/Landmark_Groundtruth.dat") << "6 4 2 0 0\n7 3 -1 0 0\n8 6 0.5 0 0\n";
    return d;
  }();
  return dir;
}

void write(const std::string& name, std::string_view text) {
  std::ofstream(folder() + "/" + name, std::ios::binary)
      .write(text.data(), static_cast<std::streamsize>(text.size()));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const size_t a = in.find('|');
  const size_t b = a == std::string_view::npos ? a : in.find('|', a + 1);
  write("Robot1_Odometry.dat", in.substr(0, a));
  write("Robot1_Measurement.dat",
        a == std::string_view::npos ? std::string_view() : in.substr(a + 1, b - a - 1));
  write("truth.dat", b == std::string_view::npos ? std::string_view() : in.substr(b + 1));
  for (const bool with_truth : {false, true}) {
    poleslam::mrclam::DatasetOptions o;
    o.dir = folder();
    o.known_ids = true;
    o.emit_settings = false;
    o.groundtruth_file = with_truth ? folder() + "/truth.dat" : "none";
    poleslam::mrclam::DatasetReader r;
    std::string err;
    if (!r.open(o, &err)) continue;
    poleslam::logio::Record rec;
    double last = 0.0;
    int64_t scans = 0, obs = 0;
    poleslam::logio::ReadStatus st = poleslam::logio::ReadStatus::kRecord;
    for (int n = 0; n < 1000000; ++n) {
      st = r.next(&rec, &err);
      if (st != poleslam::logio::ReadStatus::kRecord) break;
      double t = -1.0;
      if (rec.type == poleslam::logio::RecordType::kTwist) {
        t = rec.twist.t_s;
        if (!std::isfinite(rec.twist.v_mps) || !std::isfinite(rec.twist.omega_radps))
          __builtin_trap();
      } else if (rec.type == poleslam::logio::RecordType::kScan) {
        t = rec.scan_t_s;
        ++scans;
        obs += rec.scan.count;
        if (rec.scan.count <= 0 ||
            rec.scan.count > static_cast<int32_t>(poleslam::estimator::kMaxObservations))
          __builtin_trap();
        for (int32_t k = 0; k < rec.scan.count; ++k) {
          if (!(rec.scan.obs[k].range_m > 0.0f) || !std::isfinite(rec.scan.obs[k].bearing_rad))
            __builtin_trap();
        }
      } else if (rec.type == poleslam::logio::RecordType::kTruth) {
        t = rec.truth.t_s;
        if (!std::isfinite(rec.truth.x_m) || !std::isfinite(rec.truth.theta_rad)) __builtin_trap();
      }
      if (t >= 0.0) {
        if (t < last) __builtin_trap();  // one clock, never backwards
        last = t;
      }
    }
    const poleslam::mrclam::DatasetStats& s = r.stats();
    if (s.scans != scans || s.observations != obs) __builtin_trap();
    // After an error the frame being read is not emitted; at a clean end every kept row is.
    if (st == poleslam::logio::ReadStatus::kEnd &&
        s.observations != s.landmark_detections + s.clutter_detections - s.scan_overflow_dropped)
      __builtin_trap();
  }
  return 0;
}
