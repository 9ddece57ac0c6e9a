format: 1
grid: ieee36
dataset: null
seed: 3000
episodes: 300
transitions: 4518
topology_changes: 3861
mean_survival: 848.2666666666667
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
wall_seconds: 1512.3
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: f959a1267694a827a7997639b1091bbebce79c9f
  git_dirty: false
  command: magrid teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85
    --workers 1 --all-candidates --out experiments/loading-ieee36/teach
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.3.2
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-24T22:27:47Z'
