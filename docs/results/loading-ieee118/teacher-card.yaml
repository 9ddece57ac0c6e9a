format: 1
grid: ieee118
dataset: null
seed: 3000
episodes: 200
transitions: 1197
topology_changes: 1152
mean_survival: 260.445
danger_rho: null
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
wall_seconds: 1682.0
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: f959a1267694a827a7997639b1091bbebce79c9f
  git_dirty: false
  command: magrid teach --env ieee118 --episodes 200 --seed 3000 --workers 2 --all-candidates
    --out experiments/loading-ieee118/teach
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.3.2
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-25T00:00:57Z'
