// platform/cli/trajectory_out.hpp: `--trajectory` / `--truth-trajectory` of sim and replay.
#pragma once

#include <cstdint>
#include <string>

#include "pipeline/slam_runner.hpp"

namespace poleslam::cli {

/// Writes the runner's estimates to `estimate_path` and its truth poses to `truth_path` in TUM
/// format (logio/tum.hpp); an empty path is skipped. `time_offset_us` is added to every stamp.
/// @return false with *error.
bool write_trajectories(const pipeline::SlamRunner& runner, const std::string& estimate_path,
                        const std::string& truth_path, uint64_t time_offset_us,
                        const std::string& comment, std::string* error);

}  // namespace poleslam::cli
