# The short suite (docs/eval.md): four suite worlds, 3 seeds, 500 particles, the true noise and
# twice it; about 15 s on one core. The ctest `test_suite_short` (label accuracy) checks its
# goals (the warehouse adds about 2 s). They guard the filter against regressions: each bound is about twice the worst figure
# measured on these seeds on main f2a3e6e (site map and recall; defaults still being chosen):
# pose 5.0 cm in the halls, 5.3 cm in the corridor, map 6.9 cm, nothing missed or spurious.
# Tighten them as the filter settles. The issue's own goals are in full.yaml.
# The busy warehouse guards reflector extraction's standout test (a strip seen edge-on is no
# pole): without it these seeds end with 3-4 spurious landmarks; with it, 0.
name: short
seeds: 1-3
particles: 500
mode: fastslam1
noise_scales: [1, 2]
goals:
  - {score: rejected_inputs, max: 0}
  - {score: landmarks_missed, max: 2}
  - {score: landmarks_spurious, max: 2}
  - {score: map_rmse_m, max: 0.15}
worlds:
  - world: hall_irregular.yaml
    simulator: features
    goals: [{score: pose_rmse_m, max: 0.10}]
  - world: hall_irregular.yaml
    simulator: beam
    goals: [{score: pose_rmse_m, max: 0.10}]
  - world: offset_slip.yaml
    simulator: features
    goals: [{score: pose_rmse_m, max: 0.10}]
  - world: corridor_60m.yaml
    simulator: beam
    goals: [{score: pose_rmse_m, max: 0.12}]
  - world: warehouse_busy.yaml
    simulator: beam
    goals: [{score: pose_rmse_m, max: 0.10}]
