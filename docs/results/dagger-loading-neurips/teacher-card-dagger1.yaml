format: 1
grid: ieee36-neurips
dataset: null
seed: 5000
episodes: 80
transitions: 6518
topology_changes: 3282
mean_survival: 501.4125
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
roll_in:
  run: /work/main/experiments/teacher-size-neurips/buffer/runs/safety-sac+teacher+loading/seed-0
  expert_share: 0.5
  checkpoint: last
  gate: loading
  act_rho: 0.95
  decisions: 3227
all_candidates: true
wall_seconds: 1150.0
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: d7b5290ff528154930e16fecb586ff9606833961
  git_dirty: false
  command: magrid teach --env ieee36-neurips --episodes 80 --seed 5000 --danger-rho
    0.85 --workers 2 --all-candidates --policy experiments/teacher-size-neurips/buffer/runs/safety-sac+teacher+loading/seed-0
    --policy-act-rho 0.95 --out experiments/dagger-loading-neurips/dagger1
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.3.2
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-25T13:54:23Z'
