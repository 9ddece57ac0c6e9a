format: 1
grid: ieee36-neurips
dataset: null
seed: 1000
episodes: 40
transitions: 2196
topology_changes: 1756
mean_survival: 427.1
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
wall_seconds: 455.0
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: f362bd23cce10ce3ec5113842adb8c74edd7c8fe
  git_dirty: true
  command: magrid teach --env ieee36-neurips --episodes 40 --danger-rho 0.85 --workers
    2 --all-candidates --out experiments/loading-neurips/teach
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.3.2
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-24T22:00:52Z'
