format: 1
grid: /work/main/.venv/lib/python3.11/site-packages/grid2op/data/l2rpn_idf_2023
dataset:
  path: /work/main/.venv/lib/python3.11/site-packages/grid2op/data/l2rpn_idf_2023
  fingerprint: d56b896583974bca
  recognised: null
  split_file: null
seed: 1000
episodes: 40
transitions: 1691
topology_changes: 1647
mean_survival: 515.825
danger_rho: null
frame_stack: 1
max_episode_steps: null
augment: null
expert:
  name: greedy
  top: 32
  top_unsafe: 128
  stop_rho: null
roll_in: null
wall_seconds: 430.8
magrid: 0.1.0
provenance:
  magrid_version: 0.1.0
  git_commit: d30e9a02102a73f18cc183c9d608fa7191ca6216
  git_dirty: false
  command: magrid teach --env /work/main/.venv/lib/python3.11/site-packages/grid2op/data/l2rpn_idf_2023
    --episodes 40 --workers 2 --out experiments/unseen/teach-idf
  python: 3.11.7
  grid2op_version: 1.12.6
  lightsim2grid_version: 1.2.0
  torch_version: 2.13.0+cpu
  numpy_version: 2.4.6
  written_utc: '2026-12-21T23:18:46Z'
