#include "runtime/runtime.hpp"

#include <cmath>
#include <cstring>

namespace poleslam::runtime {

namespace est = poleslam::estimator;

bool parse_motion_policy(const char* text, MotionPolicy* out) {
  if (text == nullptr) return false;
  if (std::strcmp(text, "per_scan") == 0) {
    *out = MotionPolicy::kPerScan;
    return true;
  }
  if (std::strcmp(text, "per_input") == 0) {
    *out = MotionPolicy::kPerInput;
    return true;
  }
  return false;
}

const char* to_string(MotionPolicy p) {
  return p == MotionPolicy::kPerInput ? "per_input" : "per_scan";
}

Runtime::Runtime(est::Filter* filter, const RuntimeConfig& config, Sink* sink)
    : filter_(filter), config_(config), sink_(sink), monitor_(filter->config()) {
  set_twist_delay(filter->config().geometry.twist_delay_s);
  set_gyro(filter->config().geometry);
}

void Runtime::set_gyro(const est::RobotGeometry& g) {
  gyro_turn_ = g.gyro_turn;
  // The config validation keeps the timeout in [0.001, 10] s; anything else is the default.
  const double t = g.gyro_timeout_s >= 0.001f && g.gyro_timeout_s <= 10.0f ? g.gyro_timeout_s : 0.5;
  gyro_timeout_us_ = static_cast<uint64_t>(t * 1e6 + 0.5);
  const double b = g.gyro_bias_standstill_s >= 0.0f && g.gyro_bias_standstill_s <= 3600.0f
                       ? g.gyro_bias_standstill_s
                       : 1.0;
  bias_after_us_ = static_cast<uint64_t>(b * 1e6 + 0.5);
}

void Runtime::on_gyro(uint64_t stamp_us, double omega_radps) {
  ++stats_.gyro_inputs;
  if (!std::isfinite(omega_radps) || std::fabs(omega_radps) > 100.0 ||
      (have_gyro_ && stamp_us <= gyro_stamp_)) {
    ++stats_.rejected_gyro;
    return;
  }
  if (!have_gyro_ || stamp_us - gyro_stamp_ > gyro_timeout_us_) {
    // A first reading, or one after the gyro was dead: its run starts here. The gap itself is
    // not integrated (nothing is known about it); intervals reaching back into it fall back, and
    // a mark taken while it was dead (the old rate projected into the gap) is forgotten.
    if (have_gyro_) ++stats_.gyro_gaps;
    gyro_run_start_ = stamp_us;
    have_mark_ = false;
  } else {
    gyro_angle_ += gyro_rate_ * static_cast<double>(stamp_us - gyro_stamp_) * 1e-6;
  }
  have_gyro_ = true;
  gyro_stamp_ = stamp_us;
  gyro_rate_ = omega_radps;
  GyroSample& h = gyro_history_[gyro_history_next_];
  h.stamp_us = stamp_us;
  h.angle_rad = gyro_angle_;
  h.rate_radps = omega_radps;
  gyro_history_next_ = (gyro_history_next_ + 1) % kGyroHistory;
  if (gyro_history_count_ < kGyroHistory) ++gyro_history_count_;
}

void Runtime::sync_gyro_mark(uint64_t t_us) {
  // A motion run starts at t: the gyro is integrated from t on (what it read before is no turn
  // of this run).
  if (!gyro_turn_ || !have_gyro_) return;
  have_mark_ = true;
  gyro_mark_us_ = t_us;
  gyro_mark_angle_ = gyro_angle_at(t_us);
}

double Runtime::gyro_angle_at(uint64_t t_us) const {
  // The integral at t from the latest reading at or before t (each rate holds forward from its
  // stamp): exact for any t the recent history covers, so a motion stamp that falls before gyro
  // readings already in (a gyro faster than the odometry, a delayed twist) costs nothing. Older
  // than the history: projected back from its oldest entry.
  const GyroSample* s = nullptr;
  for (int32_t i = 1; i <= gyro_history_count_; ++i) {
    s = &gyro_history_[(gyro_history_next_ - i + kGyroHistory) % kGyroHistory];
    if (s->stamp_us <= t_us) break;
  }
  if (s == nullptr) return 0.0;
  return s->angle_rad +
         s->rate_radps * (static_cast<double>(t_us) - static_cast<double>(s->stamp_us)) * 1e-6;
}

bool Runtime::take_gyro_turn(uint64_t from_us, uint64_t until_us, bool still, double* turn_rad) {
  if (!have_gyro_) return false;
  // The mark is the integral at the end of the interval consumed last; an interval that does not
  // start there (the first of a twist run, the first after a wheel input without an interval)
  // starts from the integral at its own start.
  const double at_from =
      have_mark_ && gyro_mark_us_ == from_us ? gyro_mark_angle_ : gyro_angle_at(from_us);
  const double at_until = gyro_angle_at(until_us);
  const double raw = at_until - at_from;
  const bool live = from_us >= gyro_run_start_ && until_us <= gyro_stamp_ + gyro_timeout_us_;
  have_mark_ = live;  // a dead gyro's projection is no start for the next interval
  gyro_mark_us_ = until_us;
  gyro_mark_angle_ = at_until;
  const uint64_t span_us = until_us > from_us ? until_us - from_us : 0;
  if (!live || !still) {
    // A standstill ends. One long enough joins the bias's evidence (every such standstill so
    // far, weighted by its length: a constant bias, known better with every stop); a shorter one,
    // or one the gyro did not cover throughout, is dropped.
    if (bias_after_us_ > 0 && still_us_ >= bias_after_us_) {
      bias_turn_ += still_turn_;
      bias_us_ += still_us_;
    }
    still_turn_ = 0.0;
    still_us_ = 0;
  }
  if (!live) return false;
  if (still) {
    // The wheels (or the command) say the robot stands: whatever the gyro reads is its bias.
    still_turn_ += raw;
    still_us_ += span_us;
    if (bias_after_us_ > 0 && still_us_ >= bias_after_us_) {
      if (still_us_ - span_us < bias_after_us_) ++stats_.gyro_bias_estimates;
      gyro_bias_ = (bias_turn_ + still_turn_) / (static_cast<double>(bias_us_ + still_us_) * 1e-6);
    }
    *turn_rad = 0.0;
    return true;
  }
  *turn_rad = raw - gyro_bias_ * static_cast<double>(span_us) * 1e-6;
  return true;
}

void Runtime::predict_as_twist(uint64_t stamp_us, double v_mps, double turn_rad, double dt_s) {
  // The filters refuse a twist held longer than 10 s (the backends' kMaxTwistDtS): a longer
  // interval (a scan dropout with wheel inputs) goes as equal pieces of one constant arc.
  constexpr double kPieceS = 5.0;
  const int pieces = dt_s > kPieceS ? static_cast<int>(std::ceil(dt_s / kPieceS)) : 1;
  const double piece_s = dt_s / pieces;
  const uint64_t start_us = stamp_us - static_cast<uint64_t>(dt_s * 1e6 + 0.5);
  for (int i = 1; i <= pieces; ++i) {
    est::TwistInput in;
    in.stamp_us = i == pieces ? stamp_us : start_us + static_cast<uint64_t>(i * piece_s * 1e6);
    in.dt_s = static_cast<float>(piece_s);
    in.v_mps = static_cast<float>(v_mps);
    in.omega_radps = static_cast<float>(turn_rad / dt_s);
    count_prediction(filter_->predict(in));
  }
}

void Runtime::count_prediction(est::Status s) {
  if (s == est::Status::kOk) {
    ++stats_.motion_steps;
    motion_since_publish_ = true;
  } else {
    ++stats_.rejected_motion;
  }
}

void Runtime::set_twist_delay(float delay_s) {
  // The config validation keeps it in [0, 1] s; anything else (NaN) is no delay.
  twist_delay_us_ = delay_s > 0.0f && delay_s <= 1.0f
                        ? static_cast<uint64_t>(static_cast<double>(delay_s) * 1e6 + 0.5)
                        : 0;
}

void Runtime::predict_wheels(uint64_t stamp_us, double left_rad, double right_rad) {
  if (gyro_turn_) {
    if (!have_wheel_stamp_) {
      // The first wheel input has no interval to integrate the gyro over: its increments go as
      // they are (not a fallback: nothing was missed), and the gyro counts from its stamp.
      have_wheel_stamp_ = true;
      wheel_stamp_ = stamp_us;
      sync_gyro_mark(stamp_us);
    } else if (stamp_us > wheel_stamp_) {
      const uint64_t from = wheel_stamp_;
      wheel_stamp_ = stamp_us;
      double turn = 0.0;
      const bool still = left_rad == 0.0 && right_rad == 0.0;
      if (take_gyro_turn(from, stamp_us, still, &turn)) {
        const est::RobotGeometry& g = filter_->config().geometry;
        const double dt = static_cast<double>(stamp_us - from) * 1e-6;
        const double distance = g.wheel_radius_m * (left_rad + right_rad) * 0.5;
        predict_as_twist(stamp_us, distance / dt, turn, dt);
        return;
      }
      ++stats_.gyro_fallback_steps;  // the wheels' own turn, with the wheel noise model
    } else {
      // Time went back (a caller's error; logs refuse it): no gyro interval, nothing re-counted.
      ++stats_.gyro_fallback_steps;
    }
  }
  est::WheelInput in;
  in.stamp_us = stamp_us;
  in.left_rad = static_cast<float>(left_rad);
  in.right_rad = static_cast<float>(right_rad);
  count_prediction(filter_->predict(in));
}

void Runtime::on_wheels(uint64_t stamp_us, double left_rad, double right_rad) {
  ++stats_.wheel_inputs;
  last_motion_us_ = stamp_us;
  if (config_.motion == MotionPolicy::kPerInput) {
    predict_wheels(stamp_us, left_rad, right_rad);
    return;
  }
  pending_left_ += left_rad;
  pending_right_ += right_rad;
  pending_odom_ = true;
  pending_odom_stamp_ = stamp_us;
}

void Runtime::on_twist(uint64_t stamp_us, double v_mps, double omega_radps) {
  ++stats_.twist_inputs;
  last_motion_us_ = stamp_us;
  if (twist_delay_us_ == 0) {
    flush_motion(stamp_us);
    if (!have_twist_) sync_gyro_mark(stamp_us);
    have_twist_ = true;
    twist_stamp_ = stamp_us;
    twist_v_ = v_mps;
    twist_w_ = omega_radps;
    return;
  }
  // Twists already due take effect first: a long gap between scans must not fill the queue
  // with entries whose time has passed (each still starts at its own time: no extra split).
  apply_due_twists(stamp_us);
  if (queue_count_ == kTwistQueue) {
    // Full: the oldest takes effect now (the motion up to its time is applied early) rather
    // than be lost; counted. flush_motion pops it (its time is the one flushed to).
    ++stats_.twist_queue_overflows;
    flush_motion(twist_queue_[queue_head_].effective_us);
  }
  QueuedTwist& q = twist_queue_[(queue_head_ + queue_count_) % kTwistQueue];
  q.effective_us = stamp_us + twist_delay_us_;
  q.v_mps = v_mps;
  q.omega_radps = omega_radps;
  ++queue_count_;
}

void Runtime::integrate_twist(uint64_t until_us) {
  if (have_twist_ && until_us > twist_stamp_) {
    est::TwistInput in;
    in.stamp_us = until_us;
    in.v_mps = static_cast<float>(twist_v_);
    in.omega_radps = static_cast<float>(twist_w_);
    in.dt_s = static_cast<float>(static_cast<double>(until_us - twist_stamp_) * 1e-6);
    if (gyro_turn_) {
      const double dt = static_cast<double>(until_us - twist_stamp_) * 1e-6;
      const bool still = twist_v_ == 0.0 && twist_w_ == 0.0;
      double turn = 0.0;
      if (!take_gyro_turn(twist_stamp_, until_us, still, &turn)) {
        ++stats_.gyro_fallback_steps;  // the twist's own omega (in pieces, as on the gyro path)
        turn = twist_w_ * dt;
      }
      predict_as_twist(until_us, twist_v_, turn, dt);
    } else {
      count_prediction(filter_->predict(in));
    }
    twist_stamp_ = until_us;
  }
}

void Runtime::flush_motion(uint64_t until_us) {
  if (pending_odom_) {
    predict_wheels(pending_odom_stamp_, pending_left_, pending_right_);
    pending_left_ = pending_right_ = 0.0;
    pending_odom_ = false;
  }
  apply_due_twists(until_us);
  integrate_twist(until_us);
}

void Runtime::apply_due_twists(uint64_t until_us) {
  // Delayed twists whose time has come: the one before holds until each takes over.
  while (queue_count_ > 0 && twist_queue_[queue_head_].effective_us <= until_us) {
    const QueuedTwist& q = twist_queue_[queue_head_];
    integrate_twist(q.effective_us);
    if (!have_twist_) sync_gyro_mark(q.effective_us);
    twist_stamp_ = q.effective_us;
    have_twist_ = true;
    twist_v_ = q.v_mps;
    twist_w_ = q.omega_radps;
    queue_head_ = (queue_head_ + 1) % kTwistQueue;
    --queue_count_;
  }
}

void Runtime::publish(StepKind kind, uint64_t stamp_us, bool ok) {
  motion_since_publish_ = false;
  last_publish_us_ = stamp_us;
  have_published_ = true;
  if (sink_ == nullptr) return;
  Published p;
  p.kind = kind;
  p.stamp_us = stamp_us;
  p.filter_ok = ok;
  p.estimate = &filter_->estimate();
  p.track = &monitor_.quality();
  sink_->on_published(p);
}

void Runtime::on_scan(const est::Scan& scan, int32_t dropped_observations) {
  if (dropped_observations > 0) {
    ++stats_.overfull_scans;
    stats_.dropped_observations += static_cast<uint64_t>(dropped_observations);
  }
  flush_motion(scan.stamp_us);
  const bool ok = filter_->update(scan) == est::Status::kOk;
  ++stats_.scans;
  if (scan.count == 0) ++stats_.empty_scans;
  if (!ok) ++stats_.rejected_scans;
  if (ok) monitor_.observe(scan, filter_->estimate());
  publish(StepKind::kScan, scan.stamp_us, ok);
}

void Runtime::on_raw_scan(const hal::ScanFrame& frame, uint64_t stamp_us) {
  ++stats_.raw_scans;
  const est::RawScanView view = view_of(frame, stamp_us, reflective_, valid_);
  est::ReflectorStats rs;
  const est::Status s = est::extract_reflectors(view, config_.extraction, &scan_, &rs);
  stats_.clusters += static_cast<uint64_t>(rs.clusters);
  stats_.extracted += static_cast<uint64_t>(rs.accepted);
  stats_.rejected_width += static_cast<uint64_t>(rs.rejected_width);
  stats_.rejected_narrow += static_cast<uint64_t>(rs.rejected_narrow);
  stats_.rejected_edge += static_cast<uint64_t>(rs.rejected_edge);
  stats_.rejected_range += static_cast<uint64_t>(rs.rejected_range);
  stats_.rejected_flush += static_cast<uint64_t>(rs.rejected_flush);
  stats_.invalid_beams += static_cast<uint64_t>(rs.invalid_beams);
  if (s != est::Status::kOk && s != est::Status::kCapacity) {
    // A malformed frame is not evidence of anything: no update, and the motion stays pending.
    ++stats_.rejected_raw_scans;
    return;
  }
  scan_.stamp_us = stamp_us;
  on_scan(scan_, rs.dropped_capacity);
}

void Runtime::on_tick(uint64_t now_us) {
  if (config_.odometry_only_after_us == 0) return;
  const bool queued = queue_count_ > 0 && twist_queue_[queue_head_].effective_us <= now_us;
  const bool motion =
      pending_odom_ || motion_since_publish_ || queued || (have_twist_ && now_us > twist_stamp_);
  if (!motion) return;
  const uint64_t since = have_published_ ? last_publish_us_ : 0;
  if (now_us < since + config_.odometry_only_after_us) return;
  // The thesis's withoutMeasurements: the motion so far becomes a published estimate.
  flush_motion(have_twist_ || queued ? now_us : last_motion_us_);
  ++stats_.odometry_only_steps;
  publish(StepKind::kOdometryOnly, now_us, true);
}

void Runtime::finish() {
  // Delayed twists still queued take effect in turn, each held until the next (the last one,
  // like an undelayed last twist, for no time).
  uint64_t until = have_twist_ ? twist_stamp_ : 0;
  if (queue_count_ > 0) {
    const uint64_t last = twist_queue_[(queue_head_ + queue_count_ - 1) % kTwistQueue].effective_us;
    until = last > until ? last : until;
  }
  flush_motion(until);
}

est::RawScanView view_of(const hal::ScanFrame& frame, uint64_t stamp_us, uint8_t* reflective,
                         uint8_t* valid) {
  est::RawScanView v;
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

}  // namespace poleslam::runtime
