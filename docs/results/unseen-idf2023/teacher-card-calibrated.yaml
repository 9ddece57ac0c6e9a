format: 1
grid: /work/main/.venv/lib/python3.11/site-packages/grid2op/data/l2rpn_idf_2023
dataset:
  path: /work/main/.venv/lib/python3.11/site-packages/grid2op/data/l2rpn_idf_2023
  fingerprint: d56b896583974bca
  recognised: null
  split_file: null
seed: 1000
episodes: 40
transitions: 1828
topology_changes: 1738
mean_survival: 524.125
danger_rho: null
safe_reconnect: false
frame_stack: 1
max_episode_steps: null
augment: null
expert:
  name: greedy
  top: 32
  top_unsafe: 128
  stop_rho: null
roll_in: null
wall_seconds: 255.4
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: 5c8a712dfc264c8b24520b4175c2f2618a8bbff1
  git_dirty: false
  command: magrid teach --env /work/main/.venv/lib/python3.11/site-packages/grid2op/data/l2rpn_idf_2023
    --episodes 40 --workers 2 --out experiments/unseen/teach-idf-calibrated
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.2.0
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-22T07:15:30Z'
