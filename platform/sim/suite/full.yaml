# The unseen-world suite (docs/eval.md; issue 9): every world over 10 seeds at three settings of
# the filter's sensor noise (the world's true noise x 0.5, 1, 2). Not in CI (about 10 minutes
# on one core); `poleslam eval --suite platform/sim/suite/full.yaml --threads 2`.
# The goals are the issue's: worst over seeds, fastslam1, 1,000 particles.
name: full
seeds: 1-10
particles: 1000
mode: fastslam1
noise_scales: [0.5, 1, 2]
goals:
  # No world ends with more than 2 spurious landmarks, at any noise setting.
  - {score: landmarks_spurious, max: 2}
  # Noise set 2x too low or too high does not break the map: map RMSE within twice the
  # matched-noise figure (worst against worst).
  - {score: map_rmse_m, max_ratio: 2}
worlds:
  # The issue's three world types, on both simulators.
  - world: hall_irregular.yaml
    simulator: features
    goals: [{score: pose_rmse_m, max: 0.05, scale: 1}]
  - world: hall_irregular.yaml
    simulator: beam
    goals: [{score: pose_rmse_m, max: 0.05, scale: 1}]
  - world: corridor_60m.yaml
    simulator: features
    goals: [{score: pose_rmse_m, max: 0.10, scale: 1}]
  - world: corridor_60m.yaml
    simulator: beam
    goals: [{score: pose_rmse_m, max: 0.10, scale: 1}]
  - world: site_43.yaml
    simulator: features
    goals: [{score: pose_rmse_m, max: 0.20, scale: 1}]
  - world: site_43.yaml
    simulator: beam
    goals: [{score: pose_rmse_m, max: 0.20, scale: 1}]
  # One condition at a time, hall-sized worlds (the hall's goal).
  - world: warehouse_busy.yaml
    simulator: beam
    goals: [{score: pose_rmse_m, max: 0.05, scale: 1}]
  - world: offset_slip.yaml
    simulator: features
    goals: [{score: pose_rmse_m, max: 0.05, scale: 1}]
  - world: offset_slip.yaml
    simulator: beam
    goals: [{score: pose_rmse_m, max: 0.05, scale: 1}]
  - world: misses_clutter.yaml
    simulator: features
    goals: [{score: pose_rmse_m, max: 0.05, scale: 1}]
