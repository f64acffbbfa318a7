# The gyro suite (docs/eval.md, "A gyro"): the hall and the corridor with a yaw-rate sensor, over
# 10 seeds at three settings of the filter's sensor noise, as full.yaml runs them. Run it twice,
# with and without the gyro, and compare (the worlds' other draws are the same):
#   poleslam eval --suite platform/sim/suite/gyro.yaml --threads 2 --param gyro_turn=true
#   poleslam eval --suite platform/sim/suite/gyro.yaml --threads 2
name: gyro
seeds: 1-10
particles: 1000
mode: fastslam1
noise_scales: [0.5, 1, 2]
goals:
  - {score: landmarks_spurious, max: 2}
  - {score: map_rmse_m, max_ratio: 2}
  # Every motion step took the gyro's turn (with gyro_turn on; 0 without it, trivially).
  - {score: gyro_fallback_steps, max: 0}
worlds:
  - world: hall_gyro.yaml
    simulator: features
    goals: [{score: pose_rmse_m, max: 0.05, scale: 1}]
  - world: hall_gyro.yaml
    simulator: beam
    goals: [{score: pose_rmse_m, max: 0.05, scale: 1}]
  - world: corridor_gyro.yaml
    simulator: features
    goals: [{score: pose_rmse_m, max: 0.10, scale: 1}]
  - world: corridor_gyro.yaml
    simulator: beam
    goals: [{score: pose_rmse_m, max: 0.10, scale: 1}]
