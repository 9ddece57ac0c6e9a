format: 1
grid: ieee36
dataset: null
seed: 3000
episodes: 300
transitions: 4518
topology_changes: 3861
mean_survival: 848.2666666666667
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
wall_seconds: 844.4
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: 4c074199913229204cf8c25d299b5ccb06bcdff9
  git_dirty: true
  command: magrid teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85
    --workers 2 --out experiments/teach-ieee36-300-fixed
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.2.0
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-18T14:42:54Z'
