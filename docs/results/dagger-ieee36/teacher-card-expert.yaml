format: 1
grid: ieee36
dataset: null
seed: 3000
episodes: 300
transitions: 4676
topology_changes: 3937
mean_survival: 848.6166666666667
danger_rho: 0.85
frame_stack: 1
max_episode_steps: null
augment: null
expert:
  name: greedy
  top: 32
  top_unsafe: 128
  stop_rho: null
roll_in: null
wall_seconds: 1418.7
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: 3a5bcf1026dca1726f83739b1beea564d39d1d2d
  git_dirty: true
  command: magrid teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85
    --workers 2 --out experiments/dagger-ieee36/teach-expert
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.2.0
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-19T18:44:32Z'
