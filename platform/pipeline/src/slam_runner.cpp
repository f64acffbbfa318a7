#include "pipeline/slam_runner.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>

#include "estimator/config_table.hpp"

namespace poleslam::pipeline {

SlamRunner::SlamRunner(estimator::Filter* filter, const runtime::RuntimeConfig& config)
    : runtime_(filter, config, this) {}

void SlamRunner::on_odom(uint64_t stamp_us, double left_rad, double right_rad) {
  runtime_.on_wheels(stamp_us, left_rad, right_rad);
  runtime_.on_tick(stamp_us);
}

void SlamRunner::on_twist(uint64_t stamp_us, double v_mps, double omega_radps) {
  runtime_.on_twist(stamp_us, v_mps, omega_radps);
  runtime_.on_tick(stamp_us);
}

void SlamRunner::on_gyro(uint64_t stamp_us, double omega_radps) {
  runtime_.on_gyro(stamp_us, omega_radps);
}

void SlamRunner::set_estimate_period_us(uint64_t period_us) {
  const uint64_t cap = 0xFFFFFFFFu;
  runtime_.set_odometry_only_after_us(static_cast<uint32_t>(period_us < cap ? period_us : cap));
}

void SlamRunner::on_scan(const estimator::Scan& scan, int32_t dropped_observations) {
  if (dropped_observations > 0 && runtime_.stats().overfull_scans == 0) {
    counters_.first_overfull_us = scan.stamp_us;
  }
  const auto t0 = std::chrono::steady_clock::now();
  runtime_.on_scan(scan, dropped_observations);
  const auto t1 = std::chrono::steady_clock::now();
  counters_.step_us_total += std::chrono::duration<double, std::micro>(t1 - t0).count();
}

void SlamRunner::on_published(const runtime::Published& p) {
  const estimator::Estimate& e = *p.estimate;
  const eval::TimedPose pose{p.stamp_us, e.pose.x_m, e.pose.y_m, e.pose.theta_rad};
  // A scan's update replaces an odometry-only pose recorded at the same instant: one pose per
  // stamp (trajectory tools reject repeated times).
  if (!estimates_.empty() && estimates_.back().stamp_us == p.stamp_us) {
    estimates_.back() = pose;
  } else {
    estimates_.push_back(pose);
  }
}

const RunnerCounters& SlamRunner::counters() const {
  const runtime::RuntimeStats& s = runtime_.stats();
  counters_.scans = static_cast<int64_t>(s.scans);
  counters_.motion_steps = static_cast<int64_t>(s.motion_steps);
  counters_.rejected_inputs = static_cast<int64_t>(s.rejected_motion + s.rejected_scans);
  counters_.overfull_scans = static_cast<int64_t>(s.overfull_scans);
  counters_.dropped_observations = static_cast<int64_t>(s.dropped_observations);
  return counters_;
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
  rejected_flush += s.rejected_flush;
  dropped_capacity += s.dropped_capacity;
  invalid_beams += s.invalid_beams;
}

void SlamRunner::on_truth(uint64_t stamp_us, double x_m, double y_m, double theta_rad) {
  truths_.push_back(eval::TimedPose{stamp_us, x_m, y_m, theta_rad});
}

void SlamRunner::finish() {
  runtime_.finish();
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
