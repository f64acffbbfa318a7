name: one
seeds: 4
particles: 1000
mode: fastslam1
noise_scales: [2]
worlds:
  - world: site_43.yaml
    simulator: features
