format: 1
grid: ieee36-neurips
dataset: null
seed: 1000
episodes: 160
transitions: 9255
topology_changes: 7836
mean_survival: 459.65625
danger_rho: 0.85
safe_reconnect: true
frame_stack: 1
max_episode_steps: null
augment: null
expert:
  name: greedy
  top: 32
  top_unsafe: 128
  stop_rho: null
roll_in: null
all_candidates: true
wall_seconds: 1336.2
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: c0ef3ee12dbf5210f16d43a01bfd51dd6e992c64
  git_dirty: false
  command: magrid teach --env ieee36-neurips --episodes 160 --seed 1000 --danger-rho
    0.85 --workers 2 --all-candidates --out experiments/teacher-size-neurips/teach
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.3.2
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-25T10:34:20Z'
