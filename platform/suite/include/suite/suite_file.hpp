// platform/suite/suite_file.hpp: suite files (YAML; docs/eval.md): which worlds on which
// simulator, seeds, particles, noise scales and the goals that `poleslam eval` checks.
//
//   name: full
//   seeds: 1-10                 # or [1, 2, 3], or "1-3,7"
//   particles: 1000
//   mode: fastslam1
//   noise_scales: [0.5, 1, 2]
//   goals:                      # checked for every world
//     - {score: landmarks_spurious, max: 2}
//   worlds:
//     - {world: hall.yaml, simulator: features,
//        goals: [{score: pose_rmse_m, max: 0.05, scale: 1}]}
//
// World paths are relative to the suite file's folder. Unknown keys, unknown score names and
// malformed values are errors naming the file and line. Host tooling.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "estimator/config.hpp"
#include "sim/simulator.hpp"
#include "suite/world_source.hpp"

namespace poleslam::suite {

/// A bound on one statistic (over seeds) of one score, for one world.
struct Goal {
  enum class Stat : uint8_t { kWorst, kMedian };
  enum class Bound : uint8_t {
    kMax,       ///< stat <= value
    kMin,       ///< stat >= value
    kMaxRatio,  ///< stat <= value * (the same stat at noise scale 1); not checked at scale 1
  };
  std::string score;
  Stat stat = Stat::kWorst;
  Bound bound = Bound::kMax;
  double value = 0.0;
  bool has_scale = false;  ///< only at this noise scale
  double scale = 1.0;
  int32_t line = 0;  ///< in the suite file

  /// "pose_rmse_m worst <= 0.05 at noise x1", "map_rmse_m worst <= 2 x (noise x1)".
  std::string describe() const;
};

struct SuiteWorld {
  std::string file;  ///< resolved path of the world file
  SimulatorKind simulator = SimulatorKind::kBeam;
  sim::WorldConfig world;
  std::string label;        ///< "<world name>/<simulator>", unique in a suite
  std::vector<Goal> goals;  ///< the suite's goals, then the world's own
};

struct Suite {
  std::string name;
  std::string path;
  std::vector<uint64_t> seeds;
  int32_t particles = 1000;
  estimator::Mode mode = estimator::Mode::kFastSlam1;
  std::vector<double> noise_scales{1.0};
  std::vector<SuiteWorld> worlds;
};

/// Loads a suite file and every world it names. @return false with *error ("FILE:LINE: ...").
bool load_suite(const std::string& path, Suite* out, std::string* error);
/// Same from text; `name` stands for the file in messages, `base_dir` resolves world paths.
bool parse_suite(const std::string& yaml_text, const std::string& name, const std::string& base_dir,
                 Suite* out, std::string* error);

/// "1-10", "1,3,5", "1-3,7" -> seeds in that order (duplicates are an error).
bool parse_seed_list(const std::string& text, std::vector<uint64_t>* out, std::string* error);
/// "0.5,1,2" -> positive finite scales (duplicates are an error).
bool parse_scale_list(const std::string& text, std::vector<double>* out, std::string* error);

}  // namespace poleslam::suite
