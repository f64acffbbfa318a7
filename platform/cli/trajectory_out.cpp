#include "trajectory_out.hpp"

#include <vector>

#include "logio/tum.hpp"

namespace poleslam::cli {

namespace {
bool write_one(const std::vector<eval::TimedPose>& poses, const std::string& path,
               uint64_t offset_us, const std::string& comment, std::string* error) {
  if (path.empty()) return true;
  std::vector<logio::TumPose> out;
  out.reserve(poses.size());
  for (const eval::TimedPose& p : poses) {
    out.push_back(logio::TumPose{p.stamp_us, p.x_m, p.y_m, p.theta_rad});
  }
  return logio::write_tum_file(path, out, offset_us, comment, error);
}
}  // namespace

bool write_trajectories(const pipeline::SlamRunner& runner, const std::string& estimate_path,
                        const std::string& truth_path, uint64_t time_offset_us,
                        const std::string& comment, std::string* error) {
  return write_one(runner.estimates(), estimate_path, time_offset_us, comment + ": estimate",
                   error) &&
         write_one(runner.truths(), truth_path, time_offset_us, comment + ": ground truth", error);
}

}  // namespace poleslam::cli
