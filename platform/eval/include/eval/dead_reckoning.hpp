// platform/eval/dead_reckoning.hpp: the baseline a SLAM result is compared with. Motion inputs
// are integrated exactly as the filter's motion model does (wheels_to_motion + motion_arc), with
// no noise and no measurement update, behind the estimator::Filter interface so that the same
// runner, scoring and trajectory output apply (`poleslam replay --dead-reckoning`).
// Host tooling; the map is always empty; not copyable (the interface's site map). Inputs are
// checked like the filter checks them (finite, dt in (0, 10] s); refused ones are counted in
// FilterStats::rejected_inputs.
#pragma once

#include "estimator/filter.hpp"

namespace poleslam::eval {

class DeadReckoning final : public estimator::Filter {
 public:
  estimator::Status init(const estimator::FilterConfig& config) override;
  estimator::Status reset(const estimator::Pose2& pose) override;
  estimator::Status predict(const estimator::WheelInput& input) override;
  estimator::Status predict(const estimator::TwistInput& input) override;
  /// Counts the scan; the pose does not change.
  estimator::Status update(const estimator::Scan& scan) override;
  const estimator::Estimate& estimate() const override { return estimate_; }
  const estimator::FilterStats& stats() const override { return stats_; }
  /// Always empty (capacity 0): dead reckoning maps nothing.
  const estimator::SiteMap& site_map() const override { return site_map_; }
  const estimator::FilterConfig& config() const override { return config_; }
  const char* backend_name() const override { return "dead-reckoning"; }

 private:
  estimator::FilterConfig config_;
  estimator::Estimate estimate_;
  estimator::FilterStats stats_;
  estimator::SiteMap site_map_;
  bool initialized_ = false;
};

}  // namespace poleslam::eval
