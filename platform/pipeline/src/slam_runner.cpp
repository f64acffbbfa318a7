#include "pipeline/slam_runner.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>

#include "estimator/config_table.hpp"

namespace poleslam::pipeline {

SlamRunner::SlamRunner(estimator::Filter* filter) : filter_(filter) {}

void SlamRunner::on_odom(uint64_t stamp_us, double left_rad, double right_rad) {
  pending_left_ += left_rad;
  pending_right_ += right_rad;
  pending_odom_ = true;
  pending_odom_stamp_ = stamp_us;
}

void SlamRunner::on_twist(uint64_t stamp_us, double v_mps, double omega_radps) {
  flush_motion(stamp_us);
  have_twist_ = true;
  twist_stamp_ = stamp_us;
  twist_v_ = v_mps;
  twist_w_ = omega_radps;
}

void SlamRunner::flush_motion(uint64_t until_us) {
  if (pending_odom_) {
    estimator::WheelInput in;
    in.stamp_us = pending_odom_stamp_;
    in.left_rad = static_cast<float>(pending_left_);
    in.right_rad = static_cast<float>(pending_right_);
    if (filter_->predict(in) == estimator::Status::kOk) {
      counters_.motion_steps++;
    } else {
      counters_.rejected_inputs++;
    }
    pending_left_ = pending_right_ = 0.0;
    pending_odom_ = false;
  }
  if (have_twist_ && until_us > twist_stamp_) {
    estimator::TwistInput in;
    in.stamp_us = until_us;
    in.v_mps = static_cast<float>(twist_v_);
    in.omega_radps = static_cast<float>(twist_w_);
    in.dt_s = static_cast<float>(static_cast<double>(until_us - twist_stamp_) * 1e-6);
    if (filter_->predict(in) == estimator::Status::kOk) {
      counters_.motion_steps++;
      maybe_record_after_motion(until_us);
    } else {
      counters_.rejected_inputs++;
    }
    twist_stamp_ = until_us;
  }
}

void SlamRunner::on_scan(const estimator::Scan& scan, int32_t dropped_observations) {
  if (dropped_observations > 0) {
    if (counters_.overfull_scans++ == 0) counters_.first_overfull_us = scan.stamp_us;
    counters_.dropped_observations += dropped_observations;
  }
  const auto t0 = std::chrono::steady_clock::now();
  flush_motion(scan.stamp_us);
  if (filter_->update(scan) != estimator::Status::kOk) counters_.rejected_inputs++;
  const auto t1 = std::chrono::steady_clock::now();
  counters_.step_us_total += std::chrono::duration<double, std::micro>(t1 - t0).count();
  counters_.scans++;
  record_estimate(scan.stamp_us);
}

void SlamRunner::record_estimate(uint64_t stamp_us) {
  const estimator::Estimate& e = filter_->estimate();
  const eval::TimedPose pose{stamp_us, e.pose.x_m, e.pose.y_m, e.pose.theta_rad};
  // A scan's update replaces the pose its own motion step recorded at the same instant: one
  // pose per stamp (trajectory tools reject repeated times).
  if (have_recorded_ && stamp_us == last_recorded_us_) {
    estimates_.back() = pose;
  } else {
    estimates_.push_back(pose);
  }
  have_recorded_ = true;
  last_recorded_us_ = stamp_us;
}

void SlamRunner::maybe_record_after_motion(uint64_t stamp_us) {
  if (estimate_period_us_ == 0) return;
  if (have_recorded_ && stamp_us < last_recorded_us_ + estimate_period_us_) return;
  record_estimate(stamp_us);
}

void SlamRunner::on_extracted_scan(const estimator::Scan& scan,
                                   const estimator::ReflectorStats& stats) {
  extraction_.add(stats);
  on_scan(scan, stats.dropped_capacity);
}

void ExtractionCounters::add(const estimator::ReflectorStats& s) {
  ++scans;
  clusters += s.clusters;
  accepted += s.accepted;
  rejected_width += s.rejected_width;
  rejected_narrow += s.rejected_narrow;
  rejected_edge += s.rejected_edge;
  rejected_range += s.rejected_range;
  dropped_capacity += s.dropped_capacity;
  invalid_beams += s.invalid_beams;
}

void SlamRunner::on_truth(uint64_t stamp_us, double x_m, double y_m, double theta_rad) {
  truths_.push_back(eval::TimedPose{stamp_us, x_m, y_m, theta_rad});
}

void SlamRunner::finish() {
  flush_motion(have_twist_ ? twist_stamp_ : 0);
}

estimator::RawScanView view_of(const hal::ScanFrame& frame, uint64_t stamp_us, uint8_t* reflective,
                               uint8_t* valid) {
  estimator::RawScanView v;
  const uint32_t n =
      frame.beam_count <= hal::ScanFrame::kMaxBeams ? frame.beam_count : hal::ScanFrame::kMaxBeams;
  for (uint32_t i = 0; i < n; ++i) {
    valid[i] = (frame.flags[i] & hal::kBeamValid) != 0;
    reflective[i] = valid[i] && (frame.flags[i] & hal::kBeamReflective) != 0;
  }
  v.beam_count = static_cast<int32_t>(n);
  v.start_angle_rad = frame.start_angle_rad;
  v.step_rad = frame.step_rad;
  v.range_m = frame.range_m;
  v.reflective = reflective;
  v.valid = valid;
  v.stamp_us = stamp_us;
  return v;
}

bool apply_param(const std::string& name, const std::string& value, estimator::FilterConfig* cfg,
                 bool* known, std::string* error) {
  *known = estimator::find_setting(name.c_str()) != nullptr;
  if (!*known) return true;
  estimator::SettingError why;
  if (estimator::set_setting(cfg, name.c_str(), value.c_str(), &why) != estimator::Status::kOk) {
    *error = std::string("param ") + why.text;
    return false;
  }
  return true;
}

bool parse_mode(const std::string& text, estimator::Mode* mode) {
  estimator::FilterConfig c;
  estimator::SettingError why;
  if (estimator::set_setting(&c, "mode", text.c_str(), &why) != estimator::Status::kOk)
    return false;
  *mode = c.mode;
  return true;
}

const char* mode_name(estimator::Mode mode) {
  const estimator::Setting* s = estimator::find_setting("mode");
  for (int32_t k = 0; k < s->word_count; ++k) {
    if (s->words[k].value == static_cast<int32_t>(mode)) return s->words[k].word;
  }
  return "unknown";
}

}  // namespace poleslam::pipeline
