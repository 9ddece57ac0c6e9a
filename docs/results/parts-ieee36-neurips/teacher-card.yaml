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
wall_seconds: 166.4
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: bb87be38877ce6b5f5c2339b02dfced7268fa054
  git_dirty: false
  command: magrid teach --env ieee36-neurips --episodes 40 --danger-rho 0.85 --workers
    2 --out experiments/choose-neurips/teach-neurips
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.3.2
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-23T13:42:42Z'
