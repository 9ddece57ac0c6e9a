format: 1
grid: ieee36-neurips
dataset: null
seed: 1000
episodes: 40
transitions: 2521
topology_changes: 2125
mean_survival: 443.175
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
wall_seconds: 214.9
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: e0a4e7c8b79e2e2a6d4d351dfbd0e4d4d5dcc286
  git_dirty: true
  command: magrid teach --env ieee36-neurips --episodes 40 --danger-rho 0.85 --workers
    2 --out experiments/shield-choice/teach-neurips
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.2.0
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-19T21:55:12Z'
